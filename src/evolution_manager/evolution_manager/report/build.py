"""The report of runs and campaigns: `build_report(root, out)` writes the paper's figures and tables.

Into `out`: `index.html` (one self-contained page: under the title the report's size beside the paper's
(report.paper), then every table and figure, the command lines and config that produced them, the neatnav
version and the git tree of its code) and `summary.md` (the same, images linked); per figure a PNG and
the CSV of its numbers; per table a CSV; `controllers/` (summary.json + per_env.csv of every controller
on the test mazes), `renders/` (trajectory grids), `genomes/` (each run's best genome, JSON).

At the top, the "paper vs this report" table: each claim of the paper beside this report's count, with
Wilson intervals and what that many runs can show (report.paper). At the end, the GRU nodes of each run's
best genome (and of the paper's genomes) and one row per run.

Per experiment:
- training fitness and species per generation (median and interquartile band over runs, per method);
- bearing: test success per test generation (median, IQR; I-Bug as a line), the scatter plots of every
  tested genome (a colour and marker per method, 2- and 3-metric winners highlighted, the paper's genomes
  beside them), the winners table (Fisher's exact
  test, Wilson intervals), the test-success table (Mann–Whitney U), and on the runs' test mazes: I-Bug 2,
  each method's best genome and the paper's genomes (`paper_genomes`): the controllers table (over all
  episodes, the paper's convention, and over successes only), a box plot of traj/A* over successes and
  the per-maze head-to-head against I-Bug;
- no-bearing: maximum fitness so far per run and the solved-runs table;
- each method's best genome: its network drawing and a trajectory grid.
Incomplete runs (still running, killed, cut tables) are listed; the statistics tables leave them out and
each figure that includes them says so under its title.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from evolution_manager.experiment.registry import get_experiment
from evolution_manager.report import figures as fig
from evolution_manager.report.controllers import (
    Controller,
    best_label,
    compare_on_test_set,
    paper_genome_files,
    render_controllers,
    render_no_bearing,
    slug,
    test_set_of,
)
from evolution_manager.report.discovery import (
    MARKER,
    PAPER_IBUG,
    RunData,
    best_genome_path,
    find_runs,
    load_ibug,
    printable,
)
from evolution_manager.report.files import naming
from evolution_manager.report.page import (
    H2,
    Banner,
    Block,
    Figure,
    Para,
    Pre,
    TableBlock,
    write_html,
    write_markdown,
)
from evolution_manager.report.paper import PAPER_G8, PAPER_G89, Count, paper_table, size_banner
from evolution_manager.report.provenance import commands, neat_configs, version
from evolution_manager.report.series import by_method, test_success
from evolution_manager.report.tables import (
    Table,
    controllers_table,
    gru_table,
    runs_table,
    solved_table,
    test_success_table,
    winners_table,
)
from evolution_manager.run.rundir import hidden_sibling

TITLE = "neatnav replication report"


class _Writer:
    """Collects the page blocks and the files written."""

    def __init__(self, out: Path, progress: Callable[[str], None] | None = None) -> None:
        self.out = out
        self.progress = progress  # told each step before it starts (the CLI prints a line per step)
        self.blocks: list[Block] = []
        self.files: list[Path] = []
        self.headlines: list[str] = []  # the key numbers, shown in "Summary" at the top
        self.ibug: Count | None = None  # I-Bug's successes on the test mazes, when run here

    def figure(self, paths: list[Path], caption: str, note: str = "") -> None:
        """A figure block; `note` (incomplete runs it includes) goes in front of the caption too."""
        self.files += paths
        caption = f"Note: this figure {note}. {caption}" if note else caption
        png = next(p for p in paths if p.suffix == ".png")
        data = [p.name for p in paths if p.suffix == ".csv"]
        self.blocks.append(
            Figure(
                png.relative_to(self.out).as_posix(), caption + (f" Data: {', '.join(data)}." if data else "")
            )
        )

    def table(self, table: Table) -> None:
        self.files.append(table.write(self.out))
        self.blocks.append(TableBlock(table))

    def step(self, what: str) -> None:
        """Say that the step `what` starts (no-op without a progress callback)."""
        if self.progress is not None:
            self.progress(what)

    def say(self, text: str) -> None:
        self.blocks.append(Para(text))


MARKER_HEAD = "written by `neatnav report`; the next report here replaces these files:"
RUN_FILES = ("config.toml", "generations.csv", "campaign.toml", "DONE", "checkpoints")


def _check_output(out: Path) -> None:
    """`out` may be replaced: missing, empty, or a previous report (MARKER) that holds no run data and
    (when its marker lists them) only the files that report wrote. Anything else is refused, before any
    work: `neatnav report` never deletes what it did not write."""
    if not out.exists():
        return
    if out.is_symlink() or not out.is_dir():
        raise ValueError(f"{out}: not a directory (choose another --out)")
    if not any(out.iterdir()):
        return
    marker = out / MARKER
    if marker.is_symlink() or not marker.is_file():
        raise ValueError(f"{out}: not empty and not a neatnav report (choose another --out)")
    for path in sorted(out.rglob("*")):
        if path.name in RUN_FILES:
            raise ValueError(
                f"{out}: holds run data ({path.relative_to(out)}); a report never replaces it "
                "(choose another --out)"
            )
    lines = marker.read_text(encoding="utf-8", errors="replace").splitlines()
    if lines and lines[0] == MARKER_HEAD:  # older reports listed nothing: the run-data check alone
        listed = {MARKER, *lines[1:]}
        extra = [
            p.relative_to(out).as_posix()
            for p in sorted(out.rglob("*"))
            if not p.is_dir() and p.relative_to(out).as_posix() not in listed
        ]
        if extra:
            raise ValueError(
                f"{out}: holds files the previous report did not write ({', '.join(extra[:3])}"
                f"{' ...' if len(extra) > 3 else ''}); remove them or choose another --out"
            )


def _replace_output(out: Path, new: Path) -> None:
    """Put the finished report `new` in place of `out` (checked by `_check_output`)."""
    old = None
    if out.exists() and any(out.iterdir()):
        old = hidden_sibling(out, "old")
        os.rename(out, old)
    elif out.exists():
        out.rmdir()
    os.rename(new, out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)  # rmtree follows no link


def _write_marker(out: Path) -> None:
    """MARKER, listing every file of the finished report (all that a later report may replace)."""
    names = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())
    with naming(out / MARKER):
        (out / MARKER).write_text("\n".join([MARKER_HEAD, *names]) + "\n", encoding="utf-8")


def _incomplete_note(runs: list[RunData]) -> str:
    bad = [r.name for r in runs if not r.complete]
    if not bad:
        return ""
    shown = ", ".join(bad[:4]) + (f" and {len(bad) - 4} more" if len(bad) > 4 else "")
    return f"includes {len(bad)} incomplete run(s): {shown}"


def build_report(
    root: Path,
    out: Path,
    *,
    ibug_dir: Path | None = None,
    test_envs: Path | None = None,
    render_envs: int = 6,
    paper_genomes: Path | None = None,
    command: str | None = None,
    intro: list[str] | None = None,
    bugs_dir: Path | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[Path]:
    """Write the report of every run under `root` into `out`; returns the files written.

    `progress(step)` is called as each long step starts (figures, controllers on the test mazes, renders,
    pages): `neatnav report` prints one line per step.

    `bugs_dir` (a `neatnav bugs --out` directory on the same test mazes) adds the bug-algorithm zoo beside
    the compared controllers (`_bug_zoo`).

    The report is built in a hidden sibling of `out` and replaces the previous one only once it is
    complete (a failure leaves the previous report as it was); see `_check_output` for what is replaced.
    """
    root, out = Path(root), Path(out)
    runs = find_runs(root)
    paper_files = paper_genome_files(paper_genomes)
    _check_output(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = hidden_sibling(out)
    shutil.rmtree(tmp, ignore_errors=True)  # our own pid: a leftover of this very process
    tmp.mkdir()
    try:
        files = _write_report(
            root, tmp, runs, paper_files, ibug_dir, test_envs, render_envs, command, intro, bugs_dir, progress
        )
        _write_marker(tmp)
        _check_output(out)  # again: nothing may have appeared there meanwhile
        _replace_output(out, tmp)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        name = f"{out} (writing the report)"
        if exc.filename:
            name = str(exc.filename).replace(str(tmp), str(out))
        raise OSError(exc.errno, exc.strerror or str(exc), name) from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return [out / p.relative_to(tmp) for p in files]


def _write_report(
    root: Path,
    out: Path,
    runs: list[RunData],
    paper_files: list[Path],
    ibug_dir: Path | None,
    test_envs: Path | None,
    render_envs: int,
    command: str | None,
    intro: list[str] | None,
    bugs_dir: Path | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[Path]:
    started = time.perf_counter()
    w = _Writer(out, progress)
    w.blocks.append(Banner(size_banner(runs)))
    for line in intro or []:
        w.say(line)
    _provenance(w, root, runs, command)
    summary_at = len(w.blocks)
    incomplete = [r for r in runs if not r.complete]
    if incomplete:
        w.blocks.append(H2("Incomplete runs"))
        w.say(
            f"{len(incomplete)} of {len(runs)} runs are incomplete. Figures include what they finished (and "
            "say so); the statistics tables use complete runs only."
        )
        w.blocks.append(Pre("\n".join(f"{r.name}: {r.status}" for r in incomplete)))
    reference = None
    for experiment in sorted({r.config.experiment for r in runs}):
        subset = [r for r in runs if r.config.experiment == experiment]
        w.blocks.append(H2(f"{experiment} experiment: {len(subset)} runs"))
        w.step(f"{experiment}: figures of {len(subset)} runs")
        note = _incomplete_note(subset)
        w.figure(
            fig.fitness_figure(subset, experiment, out, note),
            "Training fitness (left: best genome of each generation; right: population mean), median over "
            f"runs with the interquartile band. {training_caption(experiment)}",
            note,
        )
        w.figure(
            fig.species_figure(subset, experiment, out, note), "Species per generation, median and IQR.", note
        )
        if get_experiment(experiment).test_set:  # test-set tables and the controllers on the test mazes
            reference = _tested(
                w,
                subset,
                out,
                experiment,
                ibug_dir=ibug_dir,
                test_envs=test_envs,
                render_envs=render_envs,
                paper_files=paper_files,
            )
        else:
            _untested(w, subset, out, experiment, render_envs=render_envs)
    if bugs_dir is not None:
        _bug_zoo(w, out, Path(bugs_dir))
    complete = [r for r in runs if r.complete]
    groups = {
        e: by_method([r for r in complete if r.config.experiment == e])
        for e in sorted({r.config.experiment for r in runs})
    }
    claims = paper_table(groups, reference, w.ibug)
    w.files.append(claims.write(out))
    summary: list[Block] = [H2("Summary"), *(Para(line) for line in w.headlines), TableBlock(claims)]
    w.blocks[summary_at:summary_at] = summary
    best = _best_genomes(runs, paper_files)
    if best:
        w.blocks.append(H2("GRU nodes in the best genomes"))
        w.table(gru_table({key: [(name, path) for name, path, _ in group] for key, group in best.items()}))
    w.step("tables, the best genomes and the pages")
    w.blocks.append(H2("Every run"))
    w.table(runs_table(runs, reference))
    w.files += _copy_best_genomes(runs, out)
    w.say(f"Report written in {time.perf_counter() - started:.0f} s.")
    w.files.append(write_html(out / "index.html", TITLE, w.blocks))
    w.files.append(write_markdown(out / "summary.md", TITLE, w.blocks))
    return w.files


def training_caption(experiment: str) -> str:
    """What the training fitness of a generation is measured on, for the fitness caption."""
    spec = get_experiment(experiment)
    if spec.test_set:
        return (
            f"Every generation is trained on {spec.trials_per_generation} {spec.trials_description} that "
            "are new every generation, so the curves are noisy; the test success below is the signal that "
            "matters."
        )
    return (
        f"Every generation runs the same trials: one arena, {spec.trials_description} "
        f"({spec.trials_per_generation} trials), so a genome's fitness does not change between "
        "generations."
    )


def _best_genomes(
    runs: list[RunData], paper_files: list[Path]
) -> dict[tuple[str, str], list[tuple[str, Path, str]]]:
    """{(experiment, method): [(run name, the genome the report calls the run's best, how it was chosen)]},
    and the paper's genome files under (bearing, "paper genomes")."""
    best: dict[tuple[str, str], list[tuple[str, Path, str]]] = {}
    for run in runs:
        path = best_genome_path([run])
        if path is not None:
            chosen = (
                "best tested genome" if run.tests and path != run.best_file else "best by training fitness"
            )
            best.setdefault(run.key, []).append((run.name, path, chosen))
    if paper_files and any(get_experiment(e).test_set for e, _ in best):
        experiment = next(e for e, _ in sorted(best) if get_experiment(e).test_set)
        best[(experiment, "paper genomes")] = [(p.stem, p, "the authors' genome") for p in paper_files]
    return dict(sorted(best.items()))


def _bug_zoo(w: _Writer, out: Path, bugs_dir: Path) -> None:
    """The bug algorithms of `bugs_dir` beside the controllers compared on the test mazes (bug_zoo.csv and
    its scatter plot; evolution_manager.report.bug_zoo)."""
    from evolution_manager.report.bug_zoo import comparison_rows, scatter

    compared = out / "controllers"
    others = []
    if compared.is_dir():
        others = sorted(d for d in compared.iterdir() if (d / "summary.json").is_file())
    rows = comparison_rows(bugs_dir, others)
    w.blocks.append(H2("Bug algorithms beside the evolved controllers"))
    header = ["controller", "kind", "mazes", "success %", "traj/A* mean", "traj/A* median", "source"]
    body = [
        [r["label"], r["kind"], r["n"], f"{100 * r['success_rate']:.1f}", f"{r['traj_astar_mean']:.3f}"]
        + [f"{r['traj_astar_median']:.3f}", r["source"]]
        for r in rows
    ]
    w.table(
        Table(
            "bug_zoo",
            "McGuire et al.'s bug algorithms, I-Bug 2 and the compared controllers on the test mazes",
            header,
            body,
            "traj/A* = (path + 1 m) / A*, failures included. The bugs run among the I-Bug build's walls "
            "(`neatnav bugs`), the genomes among each maze's own, as in the rest of the report.",
        )
    )
    w.figure(
        [scatter(rows, out / "bug_zoo.png")],
        "Success against traj/A* mean (left) and median (right): bug algorithms (circles), I-Bug 2 "
        "(squares), evolved genomes (triangles).",
    )


def _provenance(w: _Writer, root: Path, runs: list[RunData], command: str | None) -> None:
    lines, specs = commands(root, runs)
    w.say(f"{version()}; written {time.strftime('%Y-%m-%d %H:%M %Z')} from {root}.")
    w.blocks.append(H2("How this was made"))
    w.blocks.append(Pre("\n".join(lines + ([command] if command else [])), ""))
    for name, text in specs:
        w.blocks.append(Pre(text, f"campaign file {name}"))
    for title, text in neat_configs(runs):
        w.blocks.append(Pre(text, f"run configuration {title}"))


def _tested(
    w: _Writer,
    runs: list[RunData],
    out: Path,
    experiment: str,
    *,
    ibug_dir: Path | None,
    test_envs: Path | None,
    render_envs: int,
    paper_files: list[Path],
) -> dict[str, Any]:
    """The sections of an experiment with a test set (bearing); returns the I-Bug reference the winners
    are counted against."""
    complete = [r for r in runs if r.complete]
    note = _incomplete_note(runs)
    test = test_set_of(runs, test_envs)
    controllers: list[Controller] = []
    if test is not None:
        w.step(
            f"{experiment}: I-Bug 2, the best genomes and the paper's on {len(test.trials.names)} test mazes"
        )
        controllers = compare_on_test_set(
            runs, test, out / "controllers", ibug_dir=ibug_dir, paper_genomes=paper_files
        )
        ibug = controllers[0]
        s = ibug.summary()
        w.ibug = Count(int(s["n_success"]), int(s["n"]))
        reference = {
            "success_rate": s["success_rate"],
            "traj_astar_mean": s["traj_astar_mean"],
            "traj_astar_median": s["traj_astar_median"],
            "label": f"{ibug.label} on the same mazes",
        }
    else:
        reference = load_ibug(ibug_dir)
        w.say(
            f"The runs' test mazes are not on this machine: no controller comparison; winners are counted "
            f"against {reference['label']}."
        )
    if test is not None and test.note:
        w.say(test.note)
    tests = {m: [t for r in group for t in r.tests] for m, group in by_method(runs).items()}
    if any(tests.values()):
        methods = {m: [r.name for r in group] for m, group in by_method(runs).items()}
        w.figure(
            fig.test_success_figure(
                test_success(runs), methods, ibug if controllers else reference, out, note
            ),
            "Test success of each run's best genome tested at each test generation: median over runs and "
            "interquartile band; the dashed line is I-Bug 2 on the same mazes. This is the signal that "
            "matters: the training fitness is measured on new mazes every generation.",
            note,
        )
        complete_methods = {m: [r.name for r in group] for m, group in by_method(complete).items()}
        success_table = test_success_table(test_success(complete), complete_methods)
        w.table(success_table)
        winners = winners_table(by_method(complete), reference)
        w.table(winners)
        w.headlines += _tested_headlines(experiment, success_table, winners, reference)
        paper_points = [
            fig.PaperPoint(
                c.label.removeprefix("paper genome "),
                float(c.summary()["success_rate"]),
                float(c.summary()["traj_astar_mean"]),
                float(c.summary()["traj_astar_median"]),
                True,
            )
            for c in controllers
            if c.kind == "paper"
        ] + [
            fig.PaperPoint(g.name, g.successes / g.mazes, g.mean, g.median, False)
            for g in (PAPER_G89, PAPER_G8)
        ]
        mean_png, median_png = fig.scatter_figures(
            {m: t for m, t in tests.items() if t}, reference, out, note, paper_points
        )
        w.figure(
            [mean_png],
            "The paper's scatter plot: every tested genome, success rate against traj/A* mean, each method "
            f"in its colour ({fig.method_legend(list(tests))}); winners are drawn larger with a "
            "green edge (2-metric: beat I-Bug on success and mean) or a purple one (3-metric: the median "
            "too). Black crosses: the paper's genome files run here on the same mazes; open diamonds: the "
            "paper's published G89 and G8 (ARGoS, 209 mazes). traj/A* = (path + 1 m) / A* over all mazes, "
            "failures included with the path they drove: a point below 1 (the red line) is not shorter "
            "than A*, it is a genome that stops or crashes early on most mazes (a low success rate and a "
            "short path).",
            note,
        )
        w.figure([median_png], "The same against the traj/A* median.", note)
    else:
        w.say("No run has a test evaluation yet (tests run every --test-every generations).")
    if controllers and test is not None:  # controllers come from the test set
        w.blocks.append(H2(f"{experiment}: controllers on the same {test.description}"))
        w.table(controllers_table(controllers, test.description, PAPER_IBUG))
        w.headlines.append(
            f"On the {test.description}: "
            + "; ".join(f"{c.label} {100 * c.success.mean():.1f} % success" for c in controllers)
            + "."
        )
        w.figure(
            fig.box_figure(controllers, out),
            "traj/A* of each controller over its successful episodes only.",
        )
        if len(controllers) > 1:
            w.figure(
                fig.head_to_head_figure(controllers[0], controllers[1:], out),
                "Per maze, each genome against I-Bug 2: who reaches the goal, and who has the shorter path "
                "when both do.",
            )
        if render_envs > 0 and controllers:
            w.step(f"{experiment}: trajectory grids of {len(controllers)} controllers")
        for path in render_controllers(controllers, test, out / "renders", render_envs):
            w.figure([path], f"Trajectories: {path.parent.name.replace('_', ' ')}.")
    _networks(w, runs, out, experiment)
    return reference


def _runs_text(n: int) -> str:
    return f"{n} run" if n == 1 else f"{n} runs"


def _tested_headlines(
    experiment: str, success: Table, winners: Table, reference: dict[str, Any]
) -> list[str]:
    """One line on test success at the last test generation, one on the winners (from the tables)."""
    lines = []
    methods = [h.removesuffix(" median %") for h in success.header if h.endswith(" median %")]
    if success.rows:
        last = success.rows[-1]
        parts = [
            f"{m} {last[success.header.index(f'{m} median %')]:.1f} % "
            f"({_runs_text(int(last[success.header.index(f'{m} runs')]))})"
            for m in methods
        ]
        p = f" (Mann–Whitney p = {last[-2]:.3g})" if "Mann–Whitney p (two-sided)" in success.header else ""
        lines.append(
            f"{experiment}, test success of the best tested genome at generation {last[0]}, median over "
            f"runs: {', '.join(parts)}{p}; {reference['label']}: {100 * reference['success_rate']:.1f} %."
        )
    rows = [r for r in winners.rows if r[1] != ""]
    if rows:
        text = ", ".join(f"{r[0]} {r[2]}/{r[1]} (2-metric) and {r[6]}/{r[1]} (3-metric)" for r in rows)
        fisher = winners.rows[-1] if winners.rows[-1][1] == "" else None
        p = f"; Fisher p = {fisher[2]:.3g} and {fisher[6]:.3g}" if fisher else ""
        lines.append(f"{experiment}, runs with a winner against {reference['label']}: {text}{p}.")
    return lines


def _untested(w: _Writer, runs: list[RunData], out: Path, experiment: str, *, render_envs: int) -> None:
    """An experiment without a test set (no-bearing): maximum fitness so far and the solved runs."""
    note = _incomplete_note(runs)
    n_trials = get_experiment(experiment).trials_per_generation
    w.figure(
        fig.max_so_far_figure(runs, out, note, experiment),
        "Maximum fitness so far of every run (a star where a run first solved the task: one genome "
        f"reached the goal in all {n_trials} trials of a generation).",
        note,
    )
    solved = solved_table(by_method([r for r in runs if r.complete]), experiment)
    w.table(solved)
    w.headlines.append(
        f"{experiment}: "
        + ", ".join(f"{row[0]} solved {row[2]} of {row[1]} runs" for row in solved.rows if row[1] != "")
        + (f" (Fisher p = {solved.rows[-1][2]:.3g})" if solved.rows and solved.rows[-1][1] == "" else "")
        + "."
    )
    if render_envs > 0:
        w.step(f"{experiment}: trajectory grids of the best genomes")
        for method, genome, grid in render_no_bearing(runs, out / "renders", experiment):
            w.figure(
                [grid], f"Trajectories of the {method} best genome ({genome.name}) on the {n_trials} trials."
            )
    _networks(w, runs, out, experiment)


def _networks(w: _Writer, runs: list[RunData], out: Path, experiment: str) -> None:
    for method, group in by_method(runs).items():
        path = best_genome_path(group)
        if path is None:
            continue
        title = f"{experiment}: {best_label(method, path)}"
        png = fig.network_figure(path, title, out / f"network_{slug(experiment)}_{slug(method)}.png")
        w.figure(
            [png],
            f"Network of the {experiment} {method} best genome ({printable(str(path))}); inputs left, wheels "
            "right; orange squares are GRU nodes.",
        )


def _copy_best_genomes(runs: list[RunData], out: Path) -> list[Path]:
    """Each run's best genome (JSON) into out/genomes/<run>_best.json: the genome the report's tables call
    the run's best (its best tested genome, else its best by training fitness); a tested run's best by
    training fitness, when it is another genome, into <run>_best_training.json."""
    target = out / "genomes"
    written = []
    files: dict[str, str] = {}
    for run in runs:
        best = best_genome_path([run])  # genome files inside the run (discovery.inside_run), never links
        base = slug(run.name.replace("/", "__"))
        copies = []
        if best is not None:
            how = "best tested genome" if run.tests and best != run.best_file else "best by training fitness"
            copies.append((best, f"{base}_best.json", how))
        if run.best_file is not None and best is not None and run.best_file != best:
            copies.append((run.best_file, f"{base}_best_training.json", "best by training fitness"))
        for source, name, how in copies:
            target.mkdir(exist_ok=True)
            path = target / name
            with naming(path):
                shutil.copyfile(source, path)
            written.append(path)
            files[name] = f"{run.name}: {how} ({printable(source.relative_to(run.path).as_posix())})"
    if written:
        about = {
            "what": "each run's best genome, neatnav genome JSON: <run>_best.json is the genome the report "
            "calls the run's best (its best tested genome on the test mazes, else its best by training "
            "fitness); <run>_best_training.json is a tested run's best by training fitness when that is "
            "another genome",
            "files": files,
        }
        with naming(target / "README.json"):
            (target / "README.json").write_text(json.dumps(about, indent=1) + "\n")
    return written
