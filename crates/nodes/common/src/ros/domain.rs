//! `ROS_DOMAIN_ID`: read from the environment and checked.

/// A `ROS_DOMAIN_ID` that is not a domain id.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("ROS_DOMAIN_ID = {value:?}: must be an integer in 0..=232 (RustDDS' port numbers overflow above)")]
pub struct DomainIdError {
    /// The value as given.
    pub value: String,
}

/// The domain id from the value of `ROS_DOMAIN_ID` (unset or empty: 0).
pub fn parse_domain_id(value: Option<&str>) -> Result<u16, DomainIdError> {
    match value.map(str::trim) {
        None | Some("") => Ok(0),
        Some(s) => s
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or_else(|| DomainIdError { value: s.into() }),
    }
}

/// The domain id from the environment (ros2-client does not read it).
pub fn domain_id() -> Result<u16, DomainIdError> {
    parse_domain_id(std::env::var("ROS_DOMAIN_ID").ok().as_deref())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn domain_ids_are_checked() {
        assert_eq!(parse_domain_id(None), Ok(0));
        assert_eq!(parse_domain_id(Some("")), Ok(0));
        assert_eq!(parse_domain_id(Some(" 7 ")), Ok(7));
        assert_eq!(parse_domain_id(Some("232")), Ok(232));
        for bad in ["233", "-1", "x", "65536", "1.5"] {
            let e = parse_domain_id(Some(bad)).unwrap_err();
            assert!(e.to_string().contains("0..=232"), "{e}");
        }
    }
}
