"""Layer 5, figures: recorders of episodes and the benchmark's figures and animations."""
