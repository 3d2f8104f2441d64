"""Give the venv an ament index, so that `ros2 run <package> <executable>` finds our nodes.

An editable pip install puts console scripts in `.venv/bin` but no ament resource markers. This writes
`share/ament_index/resource_index/packages/<pkg>`, `share/<pkg>/package.xml` (+ launch files) and
`lib/<pkg>/<exe>` links under the venv prefix; with `AMENT_PREFIX_PATH` including the venv, a Jazzy
`ros2` CLI then resolves the nodes exactly as it does for a colcon install.
"""

from __future__ import annotations

import configparser
import shutil
import sys
from pathlib import Path


def console_scripts(setup_cfg: Path) -> list[str]:
    """Executable names declared under [options.entry_points] console_scripts."""
    cfg = configparser.ConfigParser(interpolation=None)
    cfg.read(setup_cfg)
    lines = cfg.get("options.entry_points", "console_scripts", fallback="").splitlines()
    return [line.split("=")[0].strip() for line in lines if "=" in line]


def main(prefix: str, packages: list[str]) -> None:
    root = Path(__file__).resolve().parent.parent
    prefix_path = Path(prefix).resolve()
    index = prefix_path / "share" / "ament_index" / "resource_index" / "packages"
    index.mkdir(parents=True, exist_ok=True)
    for pkg in packages:
        src = root / "src" / pkg
        (index / pkg).write_text("")
        share = prefix_path / "share" / pkg
        share.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src / "package.xml", share / "package.xml")
        for data in ("launch", "config"):  # what setup.cfg's data_files install under share/<pkg>
            if (src / data).is_dir():
                shutil.copytree(src / data, share / data, dirs_exist_ok=True)
        libdir = prefix_path / "lib" / pkg
        libdir.mkdir(parents=True, exist_ok=True)
        for exe in console_scripts(src / "setup.cfg"):
            link = libdir / exe
            target = prefix_path / "bin" / exe
            if link.is_symlink() or link.exists():
                link.unlink()
            link.symlink_to(target)
    print(f"ament index written under {prefix_path} for {', '.join(packages)}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
