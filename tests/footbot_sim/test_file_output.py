"""footbot_sim holds simulation: only its I/O modules write files, and it imports no other neatnav package.

The ground floor's file output is confined to the modules named in FILE_OUTPUT_MODULES (the environment
formats, trajectory CSV, the shared experiment files of experiment_io, PNG renders), and its terminal
output to TERMINAL_OUTPUT_MODULES (the progress bar, the nodes' error lines, the config dump). Everything
else in footbot_sim (the engines, sensors, worlds, episodes, experiments, A*, the ROS nodes' library side)
computes and returns; footbot_sim.experiment, the batch of one policy on a list of environments, does not
even import the I/O modules (data in, an ExperimentRun out). The import side (no import of
ibug_controller, neatgru_controller, evolution_manager or neatnav, launch files included) is an
import-linter contract too (pyproject.toml); this test also covers files import-linter does not see
(launch files, scripts beside the package).
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parents[2] / "src" / "footbot_sim"
PACKAGE = PACKAGE_ROOT / "footbot_sim"
# footbot_sim's I/O modules: the only ones that may create, write, move or delete files.
FILE_OUTPUT_MODULES = frozenset({"environment_io.py", "trajectory.py", "experiment_io.py", "render.py"})
# ... and the only ones that print or write to the terminal (paths relative to the package).
TERMINAL_OUTPUT_MODULES = frozenset({"progress.py", "simulator_config.py", "nodes/common.py"})
# Simulation modules that must not reach the I/O or terminal modules at all, not even by importing them.
PURE_MODULES = (
    "experiment.py",
    "episode.py",
    "engine.py",
    "world.py",
    "sensors.py",
    "metrics.py",
    "policy.py",
)
WRITING_METHODS = frozenset(
    {
        "write_text", "write_bytes", "savefig", "imsave", "mkdir", "makedirs", "touch", "unlink", "rename",
        "rmdir", "rmtree", "symlink_to", "hardlink_to", "tofile", "savez", "savez_compressed", "fdopen",
        "savetxt",
    }
)  # fmt: skip
# module.function calls that write whatever their name: every shutil / tempfile call, os and numpy writers
WRITING_MODULES = {"shutil": None, "tempfile": None, "os": {"replace", "remove", "open"}, "np": {"save"}}
OTHER_PACKAGES = ("ibug_controller", "neatgru_controller", "evolution_manager", "neatnav")


def _writes(call: ast.Call) -> str | None:
    """What `call` writes, or None for a call that does not (reading a file is fine)."""
    func = call.func
    name = func.attr if isinstance(func, ast.Attribute) else func.id if isinstance(func, ast.Name) else ""
    owner = func.value.id if isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name) else ""
    if name in WRITING_METHODS or (owner in WRITING_MODULES and name in (WRITING_MODULES[owner] or {name})):
        return f"{owner + '.' if owner else ''}{name}()"
    if name == "open":  # builtin open / Path.open: only a writing mode counts
        modes = [a for a in call.args if isinstance(a, ast.Constant) and isinstance(a.value, str)]
        modes += [k.value for k in call.keywords if k.arg == "mode" and isinstance(k.value, ast.Constant)]
        text = "".join(str(getattr(m, "value", "")) for m in modes)
        if any(flag in text for flag in "wax+"):
            return f"open({text!r})"
    return None


def _python_files() -> list[Path]:
    return sorted(p for p in PACKAGE_ROOT.rglob("*.py") if "egg-info" not in str(p))


def test_only_the_io_modules_write_files() -> None:
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name in FILE_OUTPUT_MODULES and path.parent == PACKAGE:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and (what := _writes(node)):
                found.append(f"{path.relative_to(PACKAGE_ROOT)}:{node.lineno}: {what}")
    assert not found, "file output outside footbot_sim's I/O modules:\n" + "\n".join(found)


def _prints(node: ast.AST) -> str | None:
    """What `node` shows on the terminal: a print() call, sys.stdout / sys.stderr or tqdm."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "print":
        return "print()"
    streams = ("stdout", "stderr")
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.attr in streams:
        return f"{node.value.id}.{node.attr}" if node.value.id == "sys" else None
    if isinstance(node, ast.ImportFrom | ast.Import):
        modules = [node.module or ""] if isinstance(node, ast.ImportFrom) else [a.name for a in node.names]
        if any(m.split(".")[0] == "tqdm" for m in modules):
            return "tqdm"
    return None


def test_only_the_progress_and_node_modules_print() -> None:
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.relative_to(PACKAGE).as_posix() in TERMINAL_OUTPUT_MODULES:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if what := _prints(node):
                found.append(f"{path.relative_to(PACKAGE_ROOT)}:{getattr(node, 'lineno', 0)}: {what}")
    assert not found, "terminal output outside footbot_sim's progress and node modules:\n" + "\n".join(found)


def test_the_simulation_modules_import_no_io_module() -> None:
    modules = FILE_OUTPUT_MODULES | TERMINAL_OUTPUT_MODULES
    io_modules = {"footbot_sim." + name.removesuffix(".py").replace("/", ".") for name in modules}
    found = []
    for name in PURE_MODULES:
        for node in ast.walk(ast.parse((PACKAGE / name).read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module == "footbot_sim":
                imported = [f"footbot_sim.{alias.name}" for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                imported = [node.module or ""]
            elif isinstance(node, ast.Import):
                imported = [alias.name for alias in node.names]
            else:
                continue
            found += [f"{name}:{node.lineno}: {module}" for module in imported if module in io_modules]
    assert not found, "a simulation module imports an I/O module:\n" + "\n".join(found)


def test_the_scans_see_prints() -> None:
    tree = ast.parse("print(x); sys.stderr.write('x'); from tqdm import tqdm; f(x); sys.argv")
    assert sorted(w for n in ast.walk(tree) if (w := _prints(n))) == ["print()", "sys.stderr", "tqdm"]


def test_the_scan_sees_writes() -> None:
    tree = ast.parse("open(p, 'w'); p.write_text('x'); os.replace(a, b); open(p); 'a'.replace('a', 'b')")
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call)]
    assert [_writes(c) for c in calls] == ["open('w')", "p.write_text()", "os.replace()", None, None]


def test_footbot_sim_imports_no_other_package() -> None:
    found = []
    for path in _python_files():  # the package, its nodes and anything beside it (launch files)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            found += [
                f"{path.relative_to(PACKAGE_ROOT)}:{node.lineno}: {n}"
                for n in names
                if n.split(".")[0] in OTHER_PACKAGES
            ]
    assert not found, "footbot_sim imports another neatnav package:\n" + "\n".join(found)
