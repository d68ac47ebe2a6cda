"""The stick-figure kinematics of the 5-link biped.

They mirror include/biped/model.h (docs/conventions.md §2): q are relative
joint angles, theta_k = q1 + ... + qk from the upward vertical, positive
clockwise; the stance leg and torso point up the chain, the swing leg down.
tests/report_test.py checks them against inspect_model.
"""
import math

# Table 1 link lengths (m).
CALF_M = 0.38
THIGH_M = 0.39
TORSO_M = 0.80


def joint_positions(q, origin=(0.0, 0.0)):
    """World positions of ankle, knee, hip, torso top, swing knee, swing foot
    for relative angles q (5) with the stance ankle at origin."""
    theta = []
    total = 0.0
    for angle in q:
        total += angle
        theta.append(total)

    def unit(a):
        return (math.sin(a), math.cos(a))
    ax, ay = origin
    e = [unit(a) for a in theta]
    knee = (ax + CALF_M * e[0][0], ay + CALF_M * e[0][1])
    hip = (knee[0] + THIGH_M * e[1][0], knee[1] + THIGH_M * e[1][1])
    top = (hip[0] + TORSO_M * e[2][0], hip[1] + TORSO_M * e[2][1])
    swing_knee = (hip[0] - THIGH_M * e[3][0], hip[1] - THIGH_M * e[3][1])
    foot = (swing_knee[0] - CALF_M * e[4][0], swing_knee[1] - CALF_M * e[4][1])
    return {"ankle": (ax, ay), "knee": knee, "hip": hip, "top": top,
            "swing_knee": swing_knee, "swing_foot": foot}


def relative_from_absolute(theta):
    """q from absolute link angles: q1 = theta1, qk = theta_k - theta_(k-1)."""
    return [theta[0]] + [theta[k] - theta[k - 1] for k in range(1, len(theta))]
