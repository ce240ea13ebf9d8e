"""The system model: bodies, joints and the tree, with the derived quantities of Wittenburg's Sätze
1–7 (barycentres, B_ik, augmented inertias K(i), the matrix A of (2.1-4))."""

from nbody_eq.model.joints import JOINT_TYPES, JointType, Mechanism
from nbody_eq.model.system import Body, Joint, System

__all__ = ["JOINT_TYPES", "Body", "Joint", "JointType", "Mechanism", "System"]
