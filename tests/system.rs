//! System tests: one binary, modules per area.

mod scenario_facts;
