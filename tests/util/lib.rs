//! Helpers shared by the system tests (paths, scratch directories).
