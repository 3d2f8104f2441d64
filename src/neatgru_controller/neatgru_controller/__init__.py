"""neatgru_controller: NEAT and NEAT-GRU genomes, networks, the genome policy and the ask/tell search.

Public names (imported on first use; networks and policies compile numba kernels):

- genomes: `Genome`, `load_genome(path)` (original text or neatnav JSON), `save_genome(genome, path)`
  (JSON for `*.json`, else the original text);
- networks: `Network(genome)` (the reference activation, one network), `compile_networks(genomes)` (the
  batched kernel);
- `GenomePolicy.from_genomes(genomes, net_index, task_io)`: genomes as a `footbot_sim.BatchedPolicy`
  (wheel speeds in cm/s), with `network_inputs(obs, task_io, n_inputs)`, the controller's normalised
  input vector;
- search: `Population(config, seed, start=None)` with `ask()` / `tell(fitnesses)`, `start_genome`;
- configuration: `Config`, `load_config(path)` (TOML `[neat]` table), `PRESETS`, `default_config()`.
"""

import os as _os

from footbot_sim.lazy_exports import lazy_exports as _lazy_exports

# numba's OpenMP threads otherwise spin-wait between kernel calls, which starves the other core.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

_EXPORTS = {
    "Genome": "neatgru_controller.genome",
    "load_genome": "neatgru_controller.formats",
    "save_genome": "neatgru_controller.formats",
    "Network": "neatgru_controller.network",
    "compile_networks": "neatgru_controller.batched",
    "GenomePolicy": "neatgru_controller.policy",
    "network_inputs": "neatgru_controller.policy",
    "Population": "neatgru_controller.population",
    "start_genome": "neatgru_controller.population",
    "Config": "neatgru_controller.config",
    "load_config": "neatgru_controller.config",
    "PRESETS": "neatgru_controller.config",
    "default_config": "neatgru_controller.config",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = _lazy_exports(__name__, _EXPORTS)
