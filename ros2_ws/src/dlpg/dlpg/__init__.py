"""Deep latent policy gradient (Choi and Kim), numpy and torch only: the GRP
(grp), the latent policy (policy), the reward weights (weights), the DLPG and
REINFORCE updates (update, reinforce) and Algorithm 1 (trainer)."""
