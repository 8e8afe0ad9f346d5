"""Start-up: ``vborders --help`` and each ``vborders X --help`` import no heavy library; the
lazy package exports resolve; the numba warm-up tells a cold cache from a warm one."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from virtual_borders.cli.app import COMMANDS, build_parser

SRC = Path(__file__).resolve().parents[2] / "src"
HEAVY = ("matplotlib", "scipy", "skimage", "numba")
LAZY_PACKAGES = (
    "borders",
    "detection",
    "maps",
    "navigation",
    "sim",
    "sim.person",
    "teaching",
)


def _modules_after(argv: list[str]) -> set[str]:
    """The top-level modules loaded after ``main(argv)`` in a fresh interpreter."""
    script = textwrap.dedent(
        f"""
        import json, sys
        from virtual_borders.cli import main
        try:
            main({argv!r})
        except SystemExit:
            pass
        print(json.dumps(sorted({{name.split(".")[0] for name in sys.modules}})))
        """
    )
    env = {**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True
    )
    return set(json.loads(done.stdout.strip().splitlines()[-1]))


def test_top_level_help_imports_no_heavy_library_and_not_numpy() -> None:
    loaded = _modules_after(["--help"])
    assert loaded.isdisjoint((*HEAVY, "numpy", "cv2", "yaml", "PIL", "rich"))


def test_an_unknown_command_imports_no_heavy_library() -> None:
    assert _modules_after(["no-such-command"]).isdisjoint((*HEAVY, "numpy"))


@pytest.mark.parametrize("command", [c.name for c in COMMANDS])
def test_each_command_help_imports_no_heavy_library(command: str) -> None:
    assert _modules_after([command, "--help"]).isdisjoint(HEAVY)


def test_the_placeholder_help_is_the_commands_own_help() -> None:
    full = build_parser()
    light = build_parser(only=None)
    for parser in (full, light):
        assert parser._subparsers is not None
    full_help = {a.dest: a.help for a in full._subparsers._group_actions[0]._choices_actions}  # type: ignore[union-attr]
    light_help = {a.dest: a.help for a in light._subparsers._group_actions[0]._choices_actions}  # type: ignore[union-attr]
    assert full_help == light_help
    assert list(full_help) == [c.name for c in COMMANDS]


@pytest.mark.parametrize("package", LAZY_PACKAGES)
def test_lazy_exports_resolve_to_the_submodules_objects(package: str) -> None:
    module = importlib.import_module(f"virtual_borders.{package}")
    exports: dict[str, tuple[str, ...]] = module._EXPORTS
    listed = [name for names in exports.values() for name in names]
    assert sorted(listed) == sorted(module.__all__)
    assert len(set(listed)) == len(listed)
    for sub, names in exports.items():
        source = importlib.import_module(f"virtual_borders.{package}.{sub}")
        for name in names:
            assert getattr(module, name) is getattr(source, name)
    assert set(module.__all__) <= set(dir(module))
    with pytest.raises(AttributeError, match="no attribute 'nothing_here'"):
        _ = module.nothing_here


_COLD_WARM = """
import sys
sys.path.insert(0, {folder!r})
import tinykernel
from virtual_borders.warmup import WarmUp, is_cold
w = WarmUp("tiny", ("tinykernel.add_one",), lambda: tinykernel.add_one(1), 0.1)
before = is_cold(w)
w.run()
print(before, is_cold(w))
"""


def test_is_cold_reads_numbas_cache_index(tmp_path: Path) -> None:
    (tmp_path / "tinykernel.py").write_text(
        "import numba\n\n@numba.njit(cache=True)\ndef add_one(x):\n    return x + 1\n"
    )
    env = {
        **os.environ,
        "PYTHONPATH": str(SRC),
        "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
    }
    script = _COLD_WARM.format(folder=str(tmp_path))
    first = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True
    )
    assert first.stdout.split() == ["True", "False"]
    again = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True
    )
    assert again.stdout.split() == ["False", "False"]  # a new process finds the disk cache
    (tmp_path / "tinykernel.py").write_text(
        "import numba\n\n@numba.njit(cache=True)\ndef add_one(x):\n    return x + 20\n"
    )
    changed = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True
    )
    assert changed.stdout.split()[0] == "True"  # another source: the cache is stale


def test_warm_up_check_reports_a_cold_cache(tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(SRC), "NUMBA_CACHE_DIR": str(tmp_path)}
    script = "import sys; from virtual_borders.cli import main; sys.exit(main(sys.argv[1:]))"
    done = subprocess.run(
        [sys.executable, "-c", script, "warm-up", "--check"],
        check=False,
        capture_output=True,
        text=True,
        env=env,
    )
    assert done.returncode == 1
    assert "not compiled yet: the laser-spot detector's kernels" in done.stdout


def test_ensure_warm_announces_a_cold_compile_on_one_line(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import io

    from virtual_borders import warmup

    calls: list[str] = []
    cold = warmup.WarmUp("the test kernels", ("no.such.kernel",), lambda: calls.append("run"), 2.0)
    warm = warmup.WarmUp("warm kernels", (), lambda: calls.append("warm"), 1.0)
    monkeypatch.setattr(warmup, "WARM_UPS", (cold, warm))
    monkeypatch.setattr(warmup, "is_cold", lambda w: w is cold)
    stream = io.StringIO()
    assert warmup.ensure_warm(stream) == [cold]
    lines = stream.getvalue().splitlines()
    assert lines[0] == (
        "compiling the test kernels once (about 2 s; cached on disk afterwards; "
        "'vborders warm-up' does it ahead)"
    )
    assert lines[-1].startswith("compiled the test kernels in ")
    assert calls == ["run"]  # a warm set is not run again
    assert warmup.ensure_warm(io.StringIO()) == [cold]
    monkeypatch.setattr(warmup, "is_cold", lambda w: False)
    quiet = io.StringIO()
    assert warmup.ensure_warm(quiet) == [] and quiet.getvalue() == ""


def test_every_listed_warm_up_kernel_is_a_numba_kernel() -> None:
    from numba.core.dispatcher import Dispatcher

    from virtual_borders.warmup import WARM_UPS

    for warm_up in WARM_UPS:
        for name in warm_up.kernels:
            module, _, function = name.rpartition(".")
            assert isinstance(getattr(importlib.import_module(module), function), Dispatcher), name
