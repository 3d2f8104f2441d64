"""Every NEAT / NEAT-GRU hyper-parameter in one place: defaults, presets, TOML and `.ne` files.

The keys and their order follow the original positional parameter files (facts §8); a few keys at the end
name constants that the original hard-codes (weight caps, severe-mutation probabilities, …) so that one
file really holds every knob. `load_config` reads our TOML (`[neat]` table), `config_from_ne` imports an
original `.ne` file, `Config.to_toml` writes the resolved configuration back.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any


class ConfigError(ValueError):
    """A malformed configuration file or value (the message names the file, key and problem)."""


# A key's range (field metadata "range"): "non-negative" (the default), "probability" ([0, 1]), "positive"
# (an integer >= 1) or "any" (either sign).
RANGES = ("non-negative", "probability", "positive", "any")


def param(default: Any, doc: str, *, range: str = "non-negative") -> Any:  # noqa: A002 - the key's range
    """A Config field: its default, its one-line doc (written above it in TOML files) and its range (as
    neat-python's ConfigParameter)."""
    if range not in RANGES:
        raise ValueError(f"param: range {range!r} is not one of {RANGES}")
    return dataclasses.field(default=default, metadata={"doc": doc, "range": range})


@dataclass(frozen=True)
class Config:
    """NEAT parameters. Defaults = preset ap_35 (NEAT-GRU, bearing task); each field's metadata holds its
    one-line doc (`DOCS`) and range."""

    # --- the original .ne keys, in file order (facts §8) ---
    trait_param_mut_prob: float = param(
        0.5,
        "Trait mutation: a trait parameter is perturbed when U > this (traits never affect activation).",
        range="probability",
    )
    trait_mutation_power: float = param(1.0, "Trait mutation: size of a trait parameter perturbation.")
    linktrait_mut_sig: float = param(1.0, "Unused by the operators (kept for the .ne file order).")
    nodetrait_mut_sig: float = param(0.5, "Unused by the operators (kept for the .ne file order).")
    weight_mut_power: float = param(1.5, "Link-weight mutation power P: delta = +-U(0,1)*P.")
    gru_weight_mut_power: float = param(1.5, "GRU-parameter mutation power (same rule as link weights).")
    recur_prob: float = param(
        0.05, "Unused by the operators (kept for the .ne file order).", range="probability"
    )
    disjoint_coeff: float = param(1.0, "Compatibility: coefficient c_d of the raw number of disjoint genes.")
    excess_coeff: float = param(2.0, "Compatibility: coefficient c_e of the raw number of excess genes.")
    mutdiff_coeff: float = param(
        0.0, "Compatibility: coefficient of the mean |mutation_num| difference of matching genes."
    )
    gru_compat_coeff: float = param(
        0.0, "Compatibility: GRU term coefficient (0 in every original file; not implemented)."
    )
    compat_threshold: float = param(
        3.0, "Compatibility threshold: a genome joins the first species closer than this."
    )
    age_significance: float = param(
        1.0, "Fitness multiplier for species of age <= 10 (1 = no boost).", range="any"
    )
    survival_thresh: float = param(
        0.55,
        "Fraction s of each species kept as parents: floor(s*|S| + 1) best survive.",
        range="probability",
    )
    mutate_only_prob: float = param(
        1.0,
        "Probability that a baby is mutation-only (1.0 = crossover off, as in the original).",
        range="probability",
    )
    mutate_random_trait_prob: float = param(
        0.1, "Probability of mutating one random trait's parameters.", range="probability"
    )
    mutate_link_trait_prob: float = param(
        0.1, "Probability of pointing one random gene at a random trait.", range="probability"
    )
    mutate_node_trait_prob: float = param(
        0.1, "Probability of pointing one random node at a random trait.", range="probability"
    )
    mutate_link_weights_prob: float = param(
        0.8, "Probability of the link-weight mutation.", range="probability"
    )
    mutate_gene_rate_prob: float = param(
        0.1, "Link-weight mutation rate q (per-gene thresholds 1-q / 1-q-0.1).", range="probability"
    )
    mutate_gru_link_weights_prob: float = param(
        0.5, "Probability of the GRU-parameter mutation (one GRU node).", range="probability"
    )
    mutate_gru_gene_rate_prob: float = param(
        0.1, "GRU-parameter mutation rate (per-parameter thresholds as for links).", range="probability"
    )
    mutate_toggle_enable_prob: float = param(
        0.01, "Probability of toggling one random gene's enabled flag.", range="probability"
    )
    mutate_gene_reenable_prob: float = param(
        0.01, "Probability of re-enabling the first disabled gene.", range="probability"
    )
    mutate_add_node_prob: float = param(
        0.005, "Probability of splitting a gene with a new neuron.", range="probability"
    )
    mutate_add_gru_node_prob: float = param(
        0.003, "Probability of splitting a gene with a new GRU node (0 = plain NEAT).", range="probability"
    )
    mutate_add_link_prob: float = param(0.04, "Probability of adding a link.", range="probability")
    interspecies_mate_rate: float = param(
        0.001, "Crossover: probability that the father comes from another species.", range="probability"
    )
    mate_multipoint_prob: float = param(
        0.6, "Crossover: probability of multipoint crossover.", range="probability"
    )
    mate_multipoint_avg_prob: float = param(
        0.4, "Crossover: relative weight of multipoint-average (vs singlepoint).", range="probability"
    )
    mate_singlepoint_prob: float = param(
        0.0, "Crossover: relative weight of singlepoint (vs multipoint-average).", range="probability"
    )
    mate_only_prob: float = param(
        0.2, "Crossover: probability that a crossover baby is not mutated afterwards.", range="probability"
    )
    recur_only_prob: float = param(
        0.2,
        "Add link: probability of the recurrent mode (half its tries are self-loops).",
        range="probability",
    )
    pop_size: int = param(150, "Population size.", range="positive")
    dropoff_age: int = param(
        25,
        "Species stagnation: fitness x stagnation_penalty after >= dropoff_age - 1 generations without "
        "improvement.",
        range="positive",
    )
    newlink_tries: int = param(20, "Add link: attempts to find a new pair of nodes.", range="positive")
    print_every: int = param(
        199, "Original logging interval (read for .ne fidelity; the run loop decides what it logs)."
    )
    babies_stolen: int = param(0, "Stolen babies (only 0 is supported: off in every original file).")
    num_runs: int = param(1, "Number of runs (original .ne field; campaigns decide the seeds).")
    num_gens: int = param(1000, "Generations per run.", range="positive")
    num_trials: int = param(10, "Trials (environments) per genome per generation.", range="positive")
    # --- constants the original hard-codes (named here so that one file holds every knob) ---
    link_severe_prob: float = param(
        0.5,
        "Link-weight mutation: probability that a call is severe (thresholds 0.3 / 0.1). Hard-coded 0.5 "
        "in the original.",
        range="probability",
    )
    gru_severe_prob: float = param(
        0.1,
        "GRU-parameter mutation: probability of a severe call. Hard-coded 0.1 in the original.",
        range="probability",
    )
    weight_cap: float = param(8.0, "Link weights are clamped to +-this after mutation (8 in the original).")
    gru_weight_cap: float = param(
        8.0, "GRU parameters are clamped to +-this after mutation (8 in the original)."
    )
    add_node_tries: int = param(
        20,
        "Add node / add GRU: random picks for an enabled non-bias gene (20 in the original).",
        range="positive",
    )
    start_weight_range: float = param(
        1.0, "Initial population: start-genome weights drawn from U(-r, r) (r = 1 in the original)."
    )
    champion_clone_min_offspring: int = param(
        2, "A species expecting at least this many babies first clones its champion (2 in NEAT-GRU)."
    )
    stagnation_penalty: float = param(0.01, "Fitness factor of a stagnant species (0.01 in the original).")
    offspring_guard: float = param(
        1e-6, "An organism whose shared fitness is <= this expects no offspring (HEAD guard)."
    )

    def replace(self, **changes: Any) -> Config:
        """A copy with some keys changed (validated like a file)."""
        return config_from_mapping({**self.to_dict(), **changes}, source="Config.replace")

    def to_dict(self) -> dict[str, Any]:
        """Every key and value (what `config_from_mapping` reads back)."""
        return dataclasses.asdict(self)

    def to_toml(self, header: str | None = None) -> str:
        """The resolved configuration as a commented TOML document that `load_config` reads back."""
        lines = [f"# {line}" if line else "#" for line in (header or _TOML_HEADER).splitlines()]
        lines += ["", "[neat]"]
        for f in fields(self):
            lines.append(f"# {DOCS[f.name]}")
            lines.append(f"{f.name} = {_toml_value(getattr(self, f.name))}")
        return "\n".join(lines) + "\n"


# One line per key: what it does and where it comes from (each field's `doc`). Written above each key in
# TOML files.
DOCS: dict[str, str] = {f.name: f.metadata["doc"] for f in fields(Config)}

# The .ne files hold the first 41 keys, label/value pairs in this order (facts §8).
NE_KEYS: tuple[str, ...] = tuple(f.name for f in fields(Config))[:41]
# Keys the original parser reads only when the label at that position matches (optional in old files).
NE_OPTIONAL: frozenset[str] = frozenset(
    {"gru_weight_mut_power", "mutate_gene_rate_prob", "mutate_gru_gene_rate_prob"}
)
# Present in some files but never read by the original parser: skipped with its value, stays 0.
NE_IGNORED: frozenset[str] = frozenset({"mutate_delete_link_prob"})

_INT_KEYS = frozenset(f.name for f in fields(Config) if f.type in ("int", int))
_PROBABILITIES = frozenset(f.name for f in fields(Config) if f.metadata["range"] == "probability")
_POSITIVE_INTS = frozenset(f.name for f in fields(Config) if f.metadata["range"] == "positive")
_ANY_SIGN = frozenset(f.name for f in fields(Config) if f.metadata["range"] == "any")
# Upper bound of every integer key: larger values only overflow counters or exhaust memory.
MAX_INT_VALUE = 10**9
MAX_CONFIG_BYTES = 1 << 20  # a full configuration is about 10 kB

_TOML_HEADER = (
    "neatnav NEAT / NEAT-GRU configuration: every hyper-parameter of the search.\n"
    "Read with neatgru_controller.config.load_config(path). Keys missing from [neat] take the value of the\n"
    "optional `preset` key (ap_35, ap_39, ap_4_nb, ap_5_nb; default ap_35). Unknown keys are errors.\n"
    "Defaults: preset ap_35 = NEAT-GRU on the bearing task (original-system facts section 8)."
)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)  # shortest round-trip form; valid TOML for finite floats
    return '"' + str(value).replace("\\", "\\\\").replace('"', '\\"') + '"'


def _check_value(name: str, value: Any, source: str) -> int | float:
    """Type- and range-check one key; ints are accepted for float keys."""
    where = f"{source}: key {name!r}"
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where} must be a number, got {type(value).__name__} {value!r}")
    if name in _INT_KEYS:
        if isinstance(value, float):
            if not value.is_integer():
                raise ConfigError(f"{where} must be an integer, got {value!r}")
            value = int(value)
        if name in _POSITIVE_INTS and value < 1:
            raise ConfigError(f"{where} must be >= 1, got {value}")
        if value < 0:
            raise ConfigError(f"{where} must be >= 0, got {value}")
        if value > MAX_INT_VALUE:
            raise ConfigError(f"{where} must be <= {MAX_INT_VALUE}, got a {value.bit_length()}-bit integer")
        if name == "babies_stolen" and value != 0:
            raise ConfigError(f"{where}: only 0 is supported (stolen babies are off in the original runs)")
        return value
    try:
        value = float(value)
    except OverflowError:  # an integer beyond the float range
        raise ConfigError(f"{where} must be finite, got a {value.bit_length()}-bit integer") from None
    if not math.isfinite(value):
        raise ConfigError(f"{where} must be finite, got {value!r}")
    if name in _PROBABILITIES and not 0.0 <= value <= 1.0:
        raise ConfigError(f"{where} is a probability and must lie in [0, 1], got {value!r}")
    if value < 0.0 and name not in _ANY_SIGN:
        raise ConfigError(f"{where} must be >= 0, got {value!r}")
    return value


def config_from_mapping(
    data: Mapping[str, Any], source: str = "<config>", base: Config | None = None
) -> Config:
    """Validate a flat key -> value mapping; missing keys come from `base` (or the optional `preset` key)."""
    values = dict(data)
    preset = values.pop("preset", None)
    if preset is not None:
        if not isinstance(preset, str) or preset not in PRESETS:
            raise ConfigError(f"{source}: key 'preset' must be one of {sorted(PRESETS)}, got {preset!r}")
        base = PRESETS[preset]
    resolved = (base or Config()).to_dict()
    for name, value in values.items():
        if name not in resolved:
            raise ConfigError(f"{source}: unknown key {name!r} (see {DEFAULT_CONFIG_PATH.name} for the keys)")
        resolved[name] = _check_value(name, value, source)
    if resolved["mate_multipoint_avg_prob"] + resolved["mate_singlepoint_prob"] <= 0.0 and (
        resolved["mutate_only_prob"] < 1.0
    ):
        raise ConfigError(
            f"{source}: mate_multipoint_avg_prob + mate_singlepoint_prob must be > 0 when mating"
        )
    return Config(**resolved)


def parse_config_text(text: str, source: str = "<config>") -> Config:
    """Parse a TOML document holding one `[neat]` table."""
    return config_from_mapping(neat_table(text, source), source=f"{source} [neat]")


def neat_table(text: str, source: str = "<config>") -> dict[str, Any]:
    """The raw `[neat]` table of a TOML document (the keys it sets, unvalidated values)."""
    try:
        document = tomllib.loads(text)
    except RecursionError:
        raise ConfigError(f"{source}: not valid TOML: nested too deeply") from None
    except ValueError as exc:  # TOMLDecodeError, or a number literal Python will not convert
        raise ConfigError(f"{source}: not valid TOML: {exc}") from None
    unknown = sorted(set(document) - {"neat"})
    if unknown:
        raise ConfigError(
            f"{source}: unknown top-level key(s) {unknown}; the parameters live in a [neat] table"
        )
    table = document.get("neat", {})
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: 'neat' must be a table")
    return table


def load_config(path: str | Path) -> Config:
    """Read a TOML configuration file (see config/default.toml)."""
    path = Path(path)
    return parse_config_text(read_config_text(path), source=str(path))


def read_config_text(path: Path) -> str:
    """The text of a TOML configuration file; FileNotFoundError / ConfigError naming the file."""
    if not path.is_file():
        raise FileNotFoundError(f"config file not found: {path}")
    return _read_text(path, "utf-8")


def _read_text(path: Path, encoding: str, errors: str = "strict") -> str:
    """The file's text; ConfigError when it is too large or not text in `encoding`."""
    size = path.stat().st_size
    if size > MAX_CONFIG_BYTES:
        raise ConfigError(f"{path}: {size} bytes, larger than the {MAX_CONFIG_BYTES}-byte limit")
    try:
        return path.read_bytes().decode(encoding, errors)
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not {encoding.upper()} text (byte {exc.start})") from None


def write_config(path: str | Path, config: Config | str = "ap_35") -> Path:
    """Write a configuration (a Config or a preset name) as commented TOML; for `neatnav ... config`."""
    if isinstance(config, str):
        if config not in PRESETS:
            raise ConfigError(f"unknown preset {config!r}; choose one of {sorted(PRESETS)}")
        header = f"{_TOML_HEADER}\nWritten from preset {config}."
        config = PRESETS[config]
    else:
        header = None
    path = Path(path)
    path.write_text(config.to_toml(header), encoding="utf-8")
    return path


# ------------------------------------------------------------------------------------- original .ne files


def _ne_tokens(text: str) -> list[tuple[str, int]]:
    """Whitespace-separated tokens with their 1-based line numbers (the original reads with >>)."""
    return [(token, number) for number, line in enumerate(text.splitlines(), 1) for token in line.split()]


def parse_ne_text(text: str, source: str = "<.ne>") -> Config:
    """Read label/value pairs in the fixed order of NE_KEYS (labels are ignored, as in the original)."""
    tokens = _ne_tokens(text)
    values: dict[str, Any] = {}
    position = 0

    def skip_ignored() -> None:
        nonlocal position
        while position < len(tokens) and tokens[position][0] in NE_IGNORED:
            position += 2

    for name in NE_KEYS:
        skip_ignored()
        if position >= len(tokens):
            raise ConfigError(
                f"{source}: file ends before parameter {name!r} (expected {len(NE_KEYS)} pairs)"
            )
        label, line = tokens[position]
        if name in NE_OPTIONAL and label != name:
            continue  # optional parameter absent: keep the default, re-read this label for the next key
        if position + 1 >= len(tokens):
            raise ConfigError(f"{source}: line {line}: label {label!r} ({name}) has no value")
        text_value, line = tokens[position + 1]
        try:
            number: int | float = int(text_value) if name in _INT_KEYS else float(text_value)
        except ValueError:
            kind = "an integer" if name in _INT_KEYS else "a number"
            raise ConfigError(
                f"{source}: line {line}: value of {name!r} (label {label!r}) must be {kind}, "
                f"got {text_value!r}"
            ) from None
        values[name] = _check_value(name, number, f"{source}: line {line}")
        position += 2
    skip_ignored()
    if position < len(tokens):
        token, line = tokens[position]
        raise ConfigError(f"{source}: line {line}: unexpected token {token!r} after the last parameter")
    return config_from_mapping(values, source=source)


def config_from_ne(path: str | Path) -> Config:
    """Import an original positional `.ne` parameter file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f".ne parameter file not found: {path}")
    return parse_ne_text(_read_text(path, "ascii", errors="replace"), source=str(path))


def format_ne(config: Config) -> str:
    """The .ne form of a Config (label value per line, in file order)."""
    return "".join(f"{name} {getattr(config, name)}\n" for name in NE_KEYS)


# ------------------------------------------------------------------------------------------------ presets

# dict[str, Any]: keyword overrides of Config fields of several types.
_NEAT_BEARING: dict[str, Any] = dict(gru_weight_mut_power=1.5, mutate_add_gru_node_prob=0.0)
_NO_BEARING: dict[str, Any] = dict(
    weight_mut_power=0.5,
    disjoint_coeff=1.25,
    excess_coeff=1.25,
    survival_thresh=0.4,
    mutate_link_weights_prob=0.7,
    mutate_gene_rate_prob=0.5,
    mutate_add_node_prob=0.006,
    num_gens=5000,
    num_trials=5,
)

# The columns of the facts §8 table.
PRESETS: dict[str, Config] = {
    "ap_35": Config(),  # A: NEAT-GRU, bearing
    "ap_39": Config(**_NEAT_BEARING),  # B: NEAT, bearing
    "ap_4_nb": Config(  # C: NEAT-GRU, no-bearing
        **_NO_BEARING,
        gru_weight_mut_power=0.5,
        mutate_gru_link_weights_prob=0.5,
        mutate_gru_gene_rate_prob=0.3,
        mutate_add_gru_node_prob=0.006,
    ),
    "ap_5_nb": Config(  # D: NEAT, no-bearing
        **_NO_BEARING,
        gru_weight_mut_power=0.0,
        mutate_gru_link_weights_prob=0.0,
        mutate_gru_gene_rate_prob=0.0,
        mutate_add_gru_node_prob=0.0,
    ),
}

DEFAULT_CONFIG_PATH = Path(__file__).resolve().parent / "config" / "default.toml"


def default_config() -> Config:
    """The packaged config/default.toml (equal to preset ap_35)."""
    return load_config(DEFAULT_CONFIG_PATH)
