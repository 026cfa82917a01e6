"""A small non-excavation task with a resolution knob: PRPD's second example and the trainer's test bed."""

from prpd_core.toy.heat_rod import LAYOUT, HeatRodConfig, HeatRodVecEnv

__all__ = ["LAYOUT", "HeatRodConfig", "HeatRodVecEnv"]
