"""Registers isc3's Gymnasium environments. Imports nothing but gymnasium's registry, so Gymnasium can call
``register_envs`` as a plugin (the ``gymnasium.envs`` entry point in pyproject.toml, loaded by Gymnasium
0.26-0.29 while ``import gymnasium`` runs) before ``isc3.gym`` (which subclasses ``gymnasium.Env``) is
imported; ``import isc3.gym`` calls it too, which is what Gymnasium >= 1.0 needs (it loads no plugins)."""

ENV_IDS = {
    "isc3/TeleopGain-v0": "isc3.gym:TeleopGainEnv",      # the gain agent; the update agent always sends
    "isc3/TeleopUpdate-v0": "isc3.gym:TeleopUpdateEnv",  # the update agent; the gain is fixed
}


def register_envs():
    """Registers every id of ``ENV_IDS`` that is not registered yet (calling it again changes nothing)."""
    from gymnasium.envs.registration import register, registry

    for env_id, entry_point in ENV_IDS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point)
