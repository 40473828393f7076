"""Design: which supports keep the hopper clear of resonance."""
