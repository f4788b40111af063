import pytest


@pytest.fixture
def make(motor_dir):
    """An environment on the session's motors (all splits: six motors hold few held-out seeds)."""
    from agents.env import make_env

    envs = []

    def _make(**kwargs):
        env = make_env(**{"motors": str(motor_dir), "split": "all", "n_samples": 4000, **kwargs})
        envs.append(env)
        return env

    yield _make
    for env in envs:
        env.close()
