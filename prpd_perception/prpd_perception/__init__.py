"""PRPD perception: rock detector (camera), force detector (FT sensor), bucket state (joint encoders)."""
