"""Variable-resolution rock-excavation simulator: scene geometry, domain randomisation, engines, task."""
