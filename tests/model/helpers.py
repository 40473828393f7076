"""Small models with closed-form answers."""

from hopperid.model import model_from_dict


def sdof(mass_kg=2.0, stiffness_n_m=8.0e3, damping_n_s_m=12.0):
    """A mass on a spring-damper, sliding along x: one coordinate x1."""
    return model_from_dict({
        "model": {"name": "sdof", "gravity_m_s2": 9.81},
        "body": [{"name": "mass", "mass_kg": mass_kg,
                  "inertia_kg_m2": {"xx": 1.0, "yy": 1.0, "zz": 1.0},
                  "joint": "prismatic", "axis": "x"}],
        "element": [{"name": "spring", "body": "mass", "point_m": [0.0, 0.0, 0.0],
                     "stiffness_n_m": {"x": stiffness_n_m},
                     "damping_n_s_m": {"x": damping_n_s_m}}],
        "excitation": [{"name": "push", "body": "mass", "point_m": [0.0, 0.0, 0.0],
                        "direction": [1.0, 0.0, 0.0]}],
    })
