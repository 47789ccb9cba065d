"""The evaluator on a robot that is not the model: its trials' perturbations
compose with the variant's (snapbot_sim config/variants.yaml)."""
import numpy as np
import pytest

from snapbot_description import load_joint_table
from snapbot_evaluation.evaluate import perturbed_sim

TABLE = load_joint_table()


def test_the_evaluators_trials_compose_with_the_variant():
    cfg = {'friction_scale': [0.8, 1.2], 'mass_scale': [0.8, 1.2], 'reset_noise': 0.03}
    plain, f0, m0 = perturbed_sim(1, cfg, seed=0)
    heavy, f1, m1 = perturbed_sim(1, cfg, seed=0, robot={'mass_scale': [1.35, 1.35], 'servo_torque_scale': 0.7})
    try:
        assert (f1, m1) == (f0, pytest.approx(1.35 * m0))
        assert heavy.dynamics == (f1, pytest.approx(m1))
        np.testing.assert_allclose(heavy.model.actuator_forcerange[heavy._act, 1], 0.7 * TABLE.effort)
    finally:
        plain.close()
        heavy.close()
