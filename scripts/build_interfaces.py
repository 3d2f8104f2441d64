"""Generate and compile the ROS 2 interface packages that no PyPI wheel provides, into the venv.

    python scripts/build_interfaces.py .venv [--force]

Builds, in order, `tf2_msgs` (only `TFMessage`, the type of /tf and /tf_static; definition in
scripts/interfaces/tf2_msgs) and `neatnav_interfaces` (src/neatnav_interfaces) exactly as colcon would on
a ROS install: CMake + ament_cmake + `rosidl_generate_interfaces` with the rosidl generators and type
supports from the pinned PyPI wheels (C, C++, Python; Fast DDS and introspection type supports), installed
with the venv as the install prefix. The result is laid out like the wheels' own message packages:
`lib/python3.11/site-packages/<pkg>` (the Python classes and their C extensions), `lib/lib<pkg>__*.so`,
`share/<pkg>/msg|srv` (the definitions, which bags embed) and the ament index entries, so rclpy publishes,
subscribes and serves them over rmw_fastrtps_cpp and mcap/rosbags readers decode them.

Needs a C/C++ compiler and the Python headers (CMake comes from the pinned `cmake` wheel). A package whose
sources, pins (requirements.lock), interpreter and prefix are unchanged since its last build is skipped (a
stamp under `<prefix>/.build/interfaces`). Errors are one line naming the package and the log file.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FIXES = ROOT / "scripts" / "interfaces" / "wheel_python_includes.cmake"
# (package name, source directory); tf2_msgs first: nothing here depends on it, but it is the smaller one.
PACKAGES: tuple[tuple[str, Path], ...] = (
    ("tf2_msgs", ROOT / "scripts" / "interfaces" / "tf2_msgs"),
    ("neatnav_interfaces", ROOT / "src" / "neatnav_interfaces"),
)
# What each package must import afterwards (the proof that generation, compilation and install worked).
IMPORT_CHECK = "import tf2_msgs.msg, neatnav_interfaces.msg, neatnav_interfaces.srv"
# requirements.lock lines whose change means a rebuild: the generators, type supports and message wheels.
BUILD_PINS = ("ros-jazzy-", "cmake==", "numpy==")


class BuildError(RuntimeError):
    """A build step failed; the message names the package, the step and the log."""


def source_digest(source: Path, python: Path, prefix: Path) -> str:
    """Hash of every file of the package, the fix-up file, the pins the build uses (ROS wheels, cmake,
    numpy's headers), the interpreter and the prefix."""
    digest = hashlib.sha256()
    for file in sorted(p for p in source.rglob("*") if p.is_file()) + [FIXES]:
        digest.update(str(file.relative_to(ROOT)).encode())
        digest.update(file.read_bytes())
    pins = (ROOT / "requirements.lock").read_text().splitlines()
    digest.update("\n".join(p for p in pins if p.startswith(BUILD_PINS)).encode())
    digest.update(f"{python.resolve()}|{prefix.resolve()}".encode())
    return digest.hexdigest()


def build_environment(prefix: Path) -> dict[str, str]:
    """The venv as the only ROS prefix: CMake, ament and the generators find the wheels' packages there."""
    env = dict(os.environ)

    def prepend(name: str, value: Path) -> None:
        rest = env.get(name, "")
        env[name] = str(value) + (os.pathsep + rest if rest else "")

    prepend("PATH", prefix / "bin")
    prepend("LD_LIBRARY_PATH", prefix / "lib")
    prepend("AMENT_PREFIX_PATH", prefix)
    prepend("CMAKE_PREFIX_PATH", prefix)
    return env


def python_includes(python: Path, env: dict[str, str]) -> tuple[str, str]:
    """(Python.h directory, numpy headers) of the venv's interpreter."""
    code = "import sysconfig, numpy; print(sysconfig.get_paths()['include']); print(numpy.get_include())"
    out = subprocess.run([str(python), "-c", code], env=env, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise BuildError(f"{python}: cannot read its include directories ({out.stderr.strip()[-200:]})")
    include, numpy_include = out.stdout.split()
    if not (Path(include) / "Python.h").is_file():
        raise BuildError(f"Python headers missing: {include}/Python.h (install the python3.11 dev headers)")
    return include, numpy_include


def find_tool(name: str, prefix: Path) -> str:
    candidate = prefix / "bin" / name
    found = str(candidate) if candidate.is_file() else shutil.which(name)
    if found is None:
        raise BuildError(f"{name} not found (the pinned '{name}' wheel of requirements.lock provides it)")
    return found


def run_step(step: str, package: str, args: list[str], env: dict[str, str], log: Path) -> None:
    with log.open("a") as stream:
        stream.write(f"$ {' '.join(args)}\n")
        stream.flush()
        code = subprocess.run(args, env=env, stdout=stream, stderr=subprocess.STDOUT, check=False).returncode
    if code != 0:
        tail = log.read_text(errors="replace").strip().splitlines()[-1:] or ["no output"]
        raise BuildError(f"{package}: {step} failed (exit {code}): {tail[0][:200]} (log: {log})")


def build_package(name: str, source: Path, prefix: Path, force: bool) -> bool:
    """Configure, build and install one package into `prefix`; False when it was up to date."""
    python = prefix / "bin" / "python"
    work = prefix / ".build" / "interfaces"
    stamp = work / f"{name}.stamp"
    digest = source_digest(source, python, prefix)
    if not force and stamp.is_file() and stamp.read_text() == digest:
        return False
    env = build_environment(prefix)
    include, numpy_include = python_includes(python, env)
    cmake = find_tool("cmake", prefix)
    if shutil.which("cc", path=env["PATH"]) is None and shutil.which("gcc", path=env["PATH"]) is None:
        raise BuildError("no C compiler (cc/gcc) on PATH: the message type supports are compiled C/C++")
    build_dir = work / name
    if build_dir.exists():
        shutil.rmtree(build_dir)  # a fresh configure: cached paths of an older venv must not survive
    build_dir.mkdir(parents=True)
    log = work / f"{name}.log"
    log.write_text("")
    configure = [
        cmake,
        "-S",
        str(source),
        "-B",
        str(build_dir),
        "-DCMAKE_BUILD_TYPE=Release",
        "-DBUILD_TESTING=OFF",
        f"-DCMAKE_INSTALL_PREFIX={prefix}",
        f"-DCMAKE_PREFIX_PATH={prefix}",
        f"-DPython3_EXECUTABLE={python}",
        f"-DCMAKE_PROJECT_INCLUDE={FIXES}",
        f"-DNEATNAV_PYTHON_INCLUDE={include}",
        f"-DNEATNAV_NUMPY_INCLUDE={numpy_include}",
    ]
    run_step("cmake configure", name, configure, env, log)
    jobs = str(max(1, os.cpu_count() or 1))
    run_step("build", name, [cmake, "--build", str(build_dir), "--parallel", jobs], env, log)
    run_step("install", name, [cmake, "--install", str(build_dir)], env, log)
    stamp.write_text(digest)
    return True


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("prefix", type=Path, help="the venv to build into (its python runs the generators)")
    parser.add_argument("--force", action="store_true", help="rebuild even when nothing changed")
    args = parser.parse_args(argv)
    prefix = args.prefix.resolve()
    if not (prefix / "bin" / "python").is_file():
        print(f"error: {prefix}: not a venv (no bin/python)", file=sys.stderr)
        return 2
    started = time.perf_counter()
    try:
        built = [name for name, source in PACKAGES if build_package(name, source, prefix, args.force)]
        check = subprocess.run(
            [str(prefix / "bin" / "python"), "-c", IMPORT_CHECK],
            capture_output=True,
            text=True,
            env=build_environment(prefix),
            check=False,
        )
        if check.returncode != 0:
            last = check.stderr.strip().splitlines()[-1:] or ["no output"]
            raise BuildError(f"the generated packages do not import: {last[0]}")
    except BuildError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    names = ", ".join(built) if built else "nothing (up to date)"
    print(f"interfaces: built {names} into {prefix} in {time.perf_counter() - started:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
