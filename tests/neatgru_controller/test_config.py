"""Config: the packaged default, the four original presets (facts §8 table), TOML and .ne files."""

from __future__ import annotations

from pathlib import Path

import pytest
from neatgru_controller.config import (
    DEFAULT_CONFIG_PATH,
    DOCS,
    NE_KEYS,
    PRESETS,
    Config,
    ConfigError,
    config_from_ne,
    default_config,
    format_ne,
    load_config,
    parse_config_text,
    parse_ne_text,
    write_config,
)

# Facts §8, written out per column (A = ap_35, B = ap_39, C = ap_4_nb, D = ap_5_nb).
COMMON = dict(
    trait_param_mut_prob=0.5,
    trait_mutation_power=1.0,
    linktrait_mut_sig=1.0,
    nodetrait_mut_sig=0.5,
    recur_prob=0.05,
    mutdiff_coeff=0.0,
    gru_compat_coeff=0.0,
    compat_threshold=3.0,
    age_significance=1.0,
    mutate_only_prob=1.0,
    mutate_random_trait_prob=0.1,
    mutate_link_trait_prob=0.1,
    mutate_node_trait_prob=0.1,
    mutate_toggle_enable_prob=0.01,
    mutate_gene_reenable_prob=0.01,
    mutate_add_link_prob=0.04,
    interspecies_mate_rate=0.001,
    mate_multipoint_prob=0.6,
    mate_multipoint_avg_prob=0.4,
    mate_singlepoint_prob=0.0,
    mate_only_prob=0.2,
    recur_only_prob=0.2,
    pop_size=150,
    dropoff_age=25,
    newlink_tries=20,
    print_every=199,
    babies_stolen=0,
    num_runs=1,
)
COLUMNS = {
    # weight_mut_power, gru_weight_mut_power, disjoint, excess, survival, link_weights, gene_rate,
    # gru_link_weights, gru_gene_rate, add_node, add_gru_node, num_gens, num_trials
    "ap_35": (1.5, 1.5, 1.0, 2.0, 0.55, 0.8, 0.1, 0.5, 0.1, 0.005, 0.003, 1000, 10),
    "ap_39": (1.5, 1.5, 1.0, 2.0, 0.55, 0.8, 0.1, 0.5, 0.1, 0.005, 0.0, 1000, 10),
    "ap_4_nb": (0.5, 0.5, 1.25, 1.25, 0.4, 0.7, 0.5, 0.5, 0.3, 0.006, 0.006, 5000, 5),
    "ap_5_nb": (0.5, 0.0, 1.25, 1.25, 0.4, 0.7, 0.5, 0.0, 0.0, 0.006, 0.0, 5000, 5),
}
COLUMN_KEYS = (
    "weight_mut_power",
    "gru_weight_mut_power",
    "disjoint_coeff",
    "excess_coeff",
    "survival_thresh",
    "mutate_link_weights_prob",
    "mutate_gene_rate_prob",
    "mutate_gru_link_weights_prob",
    "mutate_gru_gene_rate_prob",
    "mutate_add_node_prob",
    "mutate_add_gru_node_prob",
    "num_gens",
    "num_trials",
)


@pytest.mark.parametrize("name", sorted(COLUMNS))
def test_presets_equal_the_facts_table(name: str) -> None:
    expected = {**COMMON, **dict(zip(COLUMN_KEYS, COLUMNS[name], strict=True))}
    actual = PRESETS[name].to_dict()
    for key, value in expected.items():
        assert actual[key] == value, f"{name}.{key}"
    assert set(expected) == set(NE_KEYS), "the table covers exactly the .ne keys"


def test_original_constants_are_the_defaults() -> None:
    c = Config()
    assert (c.link_severe_prob, c.gru_severe_prob, c.weight_cap, c.gru_weight_cap) == (0.5, 0.1, 8.0, 8.0)
    assert (c.add_node_tries, c.champion_clone_min_offspring, c.stagnation_penalty) == (20, 2, 0.01)
    assert c.offspring_guard == 1e-6


def test_default_toml_is_ap_35_and_every_key_is_commented() -> None:
    assert default_config() == PRESETS["ap_35"] == Config()
    lines = DEFAULT_CONFIG_PATH.read_text().splitlines()
    keys = [line.split("=")[0].strip() for line in lines if "=" in line and not line.startswith("#")]
    assert keys == list(Config().to_dict())
    for i, line in enumerate(lines):
        if "=" in line and not line.startswith("#"):
            assert lines[i - 1].startswith("# "), f"no comment above {line!r}"
    assert set(DOCS) == set(Config().to_dict())


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_toml_round_trip(name: str, tmp_path: Path) -> None:
    path = write_config(tmp_path / "c.toml", name)
    assert load_config(path) == PRESETS[name]
    assert parse_config_text(PRESETS[name].to_toml()) == PRESETS[name]


def test_partial_file_uses_preset_and_overrides(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    path.write_text('[neat]\npreset = "ap_5_nb"\npop_size = 40\nweight_mut_power = 2\n')
    config = load_config(path)
    assert (
        config.pop_size == 40
        and config.weight_mut_power == 2.0
        and isinstance(config.weight_mut_power, float)
    )
    assert config.num_gens == 5000 and config.mutate_add_gru_node_prob == 0.0


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("[neat]\npop_sise = 3\n", "unknown key 'pop_sise'"),
        ("[neat]\npop_size = 1.5\n", "'pop_size' must be an integer"),
        ("[neat]\npop_size = 0\n", "'pop_size' must be >= 1"),
        ('[neat]\nweight_mut_power = "big"\n', "'weight_mut_power' must be a number"),
        ("[neat]\nmutate_add_node_prob = 1.5\n", "'mutate_add_node_prob' is a probability"),
        ("[neat]\nbabies_stolen = 2\n", "'babies_stolen'"),
        ('[neat]\npreset = "ap_99"\n', "'preset' must be one of"),
        ("[run]\nx = 1\n", "unknown top-level key"),
        ("[neat\n", "not valid TOML"),
    ],
)
def test_bad_config_names_file_and_key(text: str, fragment: str, tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match="bad.toml") as info:
        load_config(path)
    assert fragment in str(info.value)


def test_missing_config_file(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="nope.toml"):
        load_config(tmp_path / "nope.toml")
    with pytest.raises(FileNotFoundError, match="nope.ne"):
        config_from_ne(tmp_path / "nope.ne")


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_ne_round_trip(name: str, tmp_path: Path) -> None:
    path = tmp_path / f"{name}.ne"
    path.write_text(format_ne(PRESETS[name]))
    assert config_from_ne(path) == PRESETS[name]


def test_ne_labels_are_positional_and_optional_ones_may_be_absent() -> None:
    text = format_ne(PRESETS["ap_4_nb"]).replace("weight_mut_power 0.5", "whatever 0.5", 1)
    assert parse_ne_text(text).weight_mut_power == 0.5  # labels are ignored
    # An old file without the three optional keys: the rest still lines up, the three keep their defaults.
    lines = [
        line
        for line in format_ne(PRESETS["ap_4_nb"]).splitlines()
        if line.split()[0]
        not in ("gru_weight_mut_power", "mutate_gene_rate_prob", "mutate_gru_gene_rate_prob")
    ]
    config = parse_ne_text("\n".join(lines))
    assert config.survival_thresh == 0.4 and config.num_trials == 5
    assert config.gru_weight_mut_power == Config().gru_weight_mut_power
    assert config.mutate_gene_rate_prob == Config().mutate_gene_rate_prob


def test_ne_delete_link_prob_is_never_read() -> None:
    text = format_ne(PRESETS["ap_35"]) + "mutate_delete_link_prob 0.7\n"
    assert parse_ne_text(text) == PRESETS["ap_35"]


@pytest.mark.parametrize(
    ("mangle", "fragment"),
    [
        (lambda t: t.replace("pop_size 150", "pop_size lots"), "line 34: value of 'pop_size'"),
        (lambda t: "\n".join(t.splitlines()[:30]), "file ends before parameter"),
        (lambda t: t + "extra 1\n", "unexpected token 'extra'"),
        (
            lambda t: t.replace("survival_thresh 0.55", "survival_thresh 7"),
            "'survival_thresh' is a probability",
        ),
    ],
)
def test_bad_ne_file_names_line_and_key(mangle, fragment: str, tmp_path: Path) -> None:
    path = tmp_path / "bad.ne"
    path.write_text(mangle(format_ne(PRESETS["ap_35"])))
    with pytest.raises(ConfigError, match="bad.ne") as info:
        config_from_ne(path)
    assert fragment in str(info.value)


def test_replace_validates() -> None:
    assert Config().replace(pop_size=10).pop_size == 10
    with pytest.raises(ConfigError, match="pop_size"):
        Config().replace(pop_size=-1)
