"""Deep latent policy gradient (Choi and Kim) for Snapbot."""
