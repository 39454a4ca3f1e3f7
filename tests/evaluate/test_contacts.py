"""contact_report: one contact set's statics, as ``meshgrasp evaluate FILE`` prints them."""

import numpy as np

from meshgrasp.evaluate.contacts import contact_report


def test_contact_report_takes_torques_about_the_origin_without_a_center():
    # Three fingertips on a cube whose centre is away from the origin: torques about the
    # origin or about the contacts' centroid give different epsilons, so the documented
    # default (the origin, as wrench_matrix takes it; it read "the centroid") is the one
    points = np.array([[-0.05, 0, 0], [0.05, 0.02, 0], [0.05, -0.02, 0]]) + [0.3, 0.2, 0.1]
    normals = [[1.0, 0, 0], [-1, 0, 0], [-1, 0, 0]]
    common = dict(friction=0.5, characteristic_length=0.0866)
    default = contact_report(points, normals, **common)
    origin = contact_report(points, normals, center=np.zeros(3), **common)
    centroid = contact_report(points, normals, center=points.mean(axis=0), **common)
    assert default == origin
    assert default["epsilon"] < 0.5 * centroid["epsilon"]
