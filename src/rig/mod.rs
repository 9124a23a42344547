//! The rig: skeleton, motion, forward kinematics and adaptation. Pure CPU, no Vulkan.
