"""Gymnasium envs of the critical segments, registered on import.

`import sim.envs` then `gymnasium.make("crux/PegInHole-Insert-v0")`, or without the import
`gymnasium.make("sim.envs:crux/PegInHole-Insert-v0")`. Gymnasium 1.x no longer loads
entry-point plugins, so there is no `gymnasium.envs` entry point.
"""

from __future__ import annotations

import gymnasium

from sim.envs.insert_env import InsertEnv, InsertEnvConfig, insert_command, move_target

ENV_IDS = {
    "crux/LegoStack-Insert-v0": "lego_stack",
    "crux/PegInHole-Insert-v0": "peg_in_hole",
    "crux/ShelfStock-Insert-v0": "shelf_stock",
    "crux/FanCover-Insert-v0": "fan_cover",
}

for _env_id, _scene in ENV_IDS.items():
    if _env_id not in gymnasium.registry:
        gymnasium.register(
            id=_env_id, entry_point="sim.envs.insert_env:InsertEnv", kwargs={"scene": _scene}
        )

__all__ = ["ENV_IDS", "InsertEnv", "InsertEnvConfig", "insert_command", "move_target"]
