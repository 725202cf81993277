"""Tests of the plant's numba cache housekeeping."""

import os
import time

from ecuboost.plant import cache


def test_index_older_than_a_source_is_dropped(tmp_path, monkeypatch):
    plant, controller = tmp_path / "plant", tmp_path / "controller"
    (plant / "__pycache__").mkdir(parents=True)
    controller.mkdir()
    (plant / "engine.py").write_text("")
    old = plant / "__pycache__" / "engine.plant_step-1.py311.nbi"
    fresh = plant / "__pycache__" / "engine.new-2.py311.nbi"
    data = plant / "__pycache__" / "engine.plant_step-1.py311.1.nbc"
    for path in (old, fresh, data):
        path.write_text("x")
    now = time.time()
    os.utime(old, (now - 100, now - 100))
    (controller / "tick.py").write_text("")
    os.utime(controller / "tick.py", (now - 50, now - 50))
    os.utime(plant / "engine.py", (now - 200, now - 200))
    os.utime(fresh, (now, now))
    monkeypatch.setattr(cache, "PLANT_DIR", plant)
    monkeypatch.setattr(cache, "SOURCE_DIRS", (plant, controller))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    cache.drop_stale_index()
    assert not old.exists() and fresh.exists() and data.exists()


def test_user_cache_dir_is_left_alone(tmp_path, monkeypatch):
    plant = tmp_path / "plant"
    (plant / "__pycache__").mkdir(parents=True)
    index = plant / "__pycache__" / "a.nbi"
    index.write_text("x")
    os.utime(index, (0, 0))
    (plant / "a.py").write_text("")
    monkeypatch.setattr(cache, "PLANT_DIR", plant)
    monkeypatch.setattr(cache, "SOURCE_DIRS", (plant,))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "elsewhere"))
    cache.drop_stale_index()
    assert index.exists()
