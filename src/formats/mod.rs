//! File formats: ASF, AMC, Pinocchio files and OBJ. Pure CPU, no Vulkan.
