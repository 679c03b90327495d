"""latent: Q-learning and Dyna agents in grid mazes (Sutton & Barto ch. 8; Tolman & Honzik 1930)."""

__version__ = "0.1.0"
