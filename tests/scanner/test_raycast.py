import numpy as np
import pytest
import trimesh

from agents.scanner import Coverage, EmbreeMissingError, RayScene, acquire


def test_first_hit_distance_on_a_sphere_matches_geometry(sphere):
    scene = RayScene(sphere)
    hits = scene.first_hits(np.array([0.0, 0.0, 1.0]), np.array([[0.0, 0.0, -1.0]]))
    assert hits.on_object[0]
    assert hits.t_m[0] == pytest.approx(0.95, abs=1e-4)
    misses = scene.first_hits(np.array([0.0, 0.0, 1.0]), np.array([[0.0, 0.0, 1.0]]))
    assert not misses.on_object[0] and np.isinf(misses.t_m[0]) and misses.face_ids[0] == -1


def test_hits_on_occluders_are_not_reported_as_object_hits(sphere):
    wall = trimesh.creation.box(extents=(1.0, 1.0, 0.01))
    wall.apply_translation((0.0, 0.0, 0.5))
    hits = RayScene(sphere, wall).first_hits(np.array([0.0, 0.0, 1.0]), np.array([[0, 0, -1.0]]))
    assert not hits.on_object[0]
    assert hits.face_ids[0] == -1
    assert hits.t_m[0] == pytest.approx(0.495, abs=1e-4)


def test_a_missing_embree_fails_loudly_instead_of_crawling(monkeypatch, sphere):
    monkeypatch.setattr(trimesh.ray, "has_embree", False)
    with pytest.raises(EmbreeMissingError, match="embreex"):
        RayScene(sphere)
    with pytest.raises(EmbreeMissingError):
        acquire(sphere, np.eye(4))
    with pytest.raises(EmbreeMissingError):
        Coverage(sphere, 10)
