"""`ros2 param get/set` over DDS (rmw_cyclonedds_cpp service mapping)."""

import harness
from test_interop import configured_kp, decoded, exact_share, p_terms


def test_ros2_param_get_and_set_change_the_gain(session):
    """GetParameters / SetParameters as `ros2 param get/set` make them under
    rmw_cyclonedds_cpp (rq/<node>/<service>Request, 16-byte request header in the
    payload); the controller's p term follows the new gain."""
    p = session.params
    assert "missing" not in p, p.get("missing")
    old = configured_kp()[0]
    (v,) = p["before"].values
    assert v.type == 3 and v.double_value == old
    (r,) = p["set"].results
    assert r.successful, r.reason
    (v,) = p["after"].values
    assert v.double_value == harness.PARAM_VALUE
    before = [s for s in p_terms(session, t_to_ns=p["sent_ns"]) if s[1] == 0]
    after = [s for s in p_terms(session, t_from_ns=p["answered_ns"] + 100_000_000) if s[1] == 0]
    assert before and after
    assert exact_share(before, lambda r: old) > 0.5
    assert exact_share(after, lambda r: harness.PARAM_VALUE) > 0.5, "the p term does not follow the new gain"
    assert exact_share(after, lambda r: old) == 0.0
    events = [m for _, m in decoded(session, "/parameter_events")]
    changed = [(e.node, c.name, c.value.double_value) for e in events for c in e.changed_parameters]
    assert (harness.PARAM_NODE, harness.PARAM_NAME, harness.PARAM_VALUE) in changed
