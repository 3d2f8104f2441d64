"""`neatnav genome show|render|convert`: inspect genome files (original text or neatnav JSON).

    neatnav genome show ../shared/genomes/bearing_neat_gru/g1
    neatnav genome render ../shared/genomes/bearing_neat_gru/g1 --out g1.png
    neatnav genome convert ../shared/genomes/bearing_neat_gru/g1 --out g1.json

Nothing here simulates: no numba import; matplotlib only for `render`.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from neatnav.parsers import add_out, check_out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    show = actions.add_parser("show", help="print a summary of a genome")
    show.add_argument("genome", type=Path, help="genome file (original text or neatnav JSON)")
    show.add_argument("--json", action="store_true", help="print the summary as JSON")
    render = actions.add_parser("render", help="draw the network as a PNG")
    render.add_argument("genome", type=Path, help="genome file (original text or neatnav JSON)")
    add_out(render, help_text="PNG file to write", directory=False, metavar="PNG")
    render.add_argument("--hide-disabled", action="store_true", help="leave disabled genes out")
    convert = actions.add_parser("convert", help="rewrite in the other format (by the --out suffix)")
    convert.add_argument("genome", type=Path, help="genome file (original text or neatnav JSON)")
    add_out(convert, help_text="G.json for JSON, any other name for text", directory=False, metavar="FILE")


def _print_summary(info: dict[str, Any]) -> None:
    by_kind = ", ".join(f"{kind} {count}" for kind, count in info["nodes_by_kind"].items())
    print(f"file:     {info['file']}")
    print(f"format:   {info['format']}")
    if "converted_from" in info:
        print(f"from:     {info['converted_from']}")
    print(f"genome:   id {info['genome_id']}")
    print(f"nodes:    {info['nodes']} ({by_kind})")
    print(f"GRU:      {len(info['gru_nodes'])} {info['gru_nodes']}")
    print(f"inputs:   {len(info['inputs'])} {info['inputs']}")
    print(f"outputs:  {len(info['outputs'])} {info['outputs']}")
    print(
        f"genes:    {info['genes']} (enabled {info['genes_enabled']}, disabled {info['genes_disabled']}, "
        f"recurrent flag {info['genes_recurrent_flag']}), max innovation {info['max_innovation']}"
    )
    print(f"traits:   {info['traits']}")


def run(args: argparse.Namespace) -> int:
    from neatgru_controller.formats import load_genome, save_genome
    from neatgru_controller.genome_summary import summary

    if args.action != "show":
        check_out(args.out, args.overwrite, directory=False)
    genome = load_genome(args.genome)
    if args.action == "show":
        info = summary(genome, args.genome)
        if args.json:
            print(json.dumps(info, indent=1))
        else:
            _print_summary(info)
    elif args.action == "render":
        from neatgru_controller.render_genome import render_genome

        if args.out.suffix.lower() != ".png":
            raise ValueError(f"--out: {args.out}: the render is a PNG; use a .png name")
        args.out.parent.mkdir(parents=True, exist_ok=True)
        render_genome(genome, args.out, title=f"{args.genome.name}", show_disabled=not args.hide_disabled)
        print(f"wrote {args.out}")
    else:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        save_genome(genome, args.out)
        print(f"wrote {args.out}")
    return 0
