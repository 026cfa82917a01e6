"""PRPD trainer: PPO with conservative policy transfer across simulation resolutions (see docs/prpd.md)."""
