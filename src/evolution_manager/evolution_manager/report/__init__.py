"""Reports of runs and campaigns: discovery, figures, tables; `build.build_report` writes them all."""
