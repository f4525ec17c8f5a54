"""π_LM's learning: training environment, imitation, cloning, PPO, Table 6.1 evaluation, model card."""
