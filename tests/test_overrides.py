"""Hydra overrides as typed: the key each sets and the values, prefixes stripped."""

from a1_softmix.overrides import override_dict, override_key


def test_override_key_strips_hydras_add_force_and_delete_prefixes():
    assert override_key("terrain=uneven") == "terrain"
    assert override_key("+task=velocity") == "task"
    assert override_key("++terrain.friction=1.6") == "terrain.friction"
    assert override_key("~seed") == "seed"
    assert override_key("+train.actor.hidden_dims=[128,64]") == "train.actor.hidden_dims"


def test_override_dict_keeps_values_with_equals_signs_and_skips_bare_flags():
    got = override_dict(["+task=dash", "checkpoint=a=b/model_5.pt", "-m", "~seed", "seed=1", "seed=2"])
    assert got == {"task": "dash", "checkpoint": "a=b/model_5.pt", "seed": "2"}
