"""``dreamtown.register()``: dreamtown's environments in gymnasium's registry,
for ``gymnasium.make("dreamtown/Env-v0", town=...)`` and ``gymnasium.make_vec``.

``import dreamtown`` calls it where gymnasium is importable.
"""

ENVIRONMENTS = {
    "dreamtown/Env-v0": {"entry_point": "dreamtown.env:Env",
                         "vector_entry_point": "dreamtown.vector:VectorEnv"},
    "dreamtown/VectorEnv-v0": {"vector_entry_point": "dreamtown.vector:VectorEnv"},
}


def register():
    """Registers dreamtown's environments with gymnasium (those not there yet)
    and returns their ids; ImportError without gymnasium."""
    try:
        import gymnasium
    except ImportError as e:
        raise ImportError("dreamtown.register() needs gymnasium, which is not "
                          "importable here (pip install gymnasium)") from e
    registry = getattr(gymnasium, "registry", None)
    if registry is None:
        from gymnasium.envs.registration import registry
    for env_id, entry_points in ENVIRONMENTS.items():
        if env_id not in registry:
            gymnasium.register(id=env_id, **entry_points)
    return list(ENVIRONMENTS)
