from __future__ import annotations

from limmt.formats.producer import Producer, config_hash


def test_config_hash_ignores_key_order_and_sees_values():
    assert config_hash({"a": 1, "b": [1, 2]}) == config_hash({"b": [1, 2], "a": 1})
    assert config_hash({"a": 1}) != config_hash({"a": 2})
    stamp = Producer(name="physics", version="1.0", config={"threshold": 90}).model_dump()
    assert stamp["config_hash"] == config_hash({"threshold": 90}) and stamp["name"] == "physics"
