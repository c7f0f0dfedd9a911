//! System tests: one binary, modules per area.
