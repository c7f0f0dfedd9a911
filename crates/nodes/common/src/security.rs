//! DDS Security switched the way ROS 2 switches it (rcl's `security.c`):
//!
//! - `ROS_SECURITY_ENABLE=true` (exactly) turns it on; anything else leaves
//!   the participant unsecured;
//! - `ROS_SECURITY_STRATEGY=Enforce` (exactly) refuses to start without
//!   valid security files; anything else is Permissive, which then runs
//!   unsecured with a WARN;
//! - `ROS_SECURITY_KEYSTORE=DIR` is an SROS2 keystore; the participant's
//!   files are in `DIR/enclaves/<enclave>` (`/` is `DIR/enclaves` itself);
//! - the enclave is `ROS_SECURITY_ENCLAVE_OVERRIDE` if set and not empty,
//!   else the `--ros-args --enclave /name` of the process, else `/`.
//!
//! The files of an enclave are SROS2's (and ros2-client's
//! `with_ros_default_names`): [`ENCLAVE_FILES`].

use std::path::{Path, PathBuf};

/// The files every enclave directory holds (SROS2's names).
pub const ENCLAVE_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

/// `ROS_SECURITY_STRATEGY`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Strategy {
    /// Refuse to start without valid security files.
    Enforce,
    /// Run unsecured (with a WARN) when the files are missing or bad.
    Permissive,
}

/// The security settings of a process, as ROS 2's variables give them.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SecurityEnv {
    /// `ROS_SECURITY_ENABLE` is `true`.
    pub enable: bool,
    /// `ROS_SECURITY_STRATEGY` is `Enforce`.
    pub enforce: bool,
    /// `ROS_SECURITY_KEYSTORE` (unset or empty: none).
    pub keystore: Option<PathBuf>,
    /// `ROS_SECURITY_ENCLAVE_OVERRIDE` (unset or empty: none).
    pub enclave_override: Option<String>,
}

/// Why a participant cannot be secured.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SecurityError {
    /// Security is on but no keystore is named.
    #[error("ROS_SECURITY_ENABLE=true but ROS_SECURITY_KEYSTORE is unset or empty (an SROS2 keystore: `wheel-loader security create-keystore DIR`)")]
    NoKeystore,
    /// The enclave name is not an absolute ROS namespace.
    #[error("enclave {0:?} is not an absolute name (/a/b, tokens [A-Za-z_][A-Za-z0-9_]*)")]
    BadEnclave(String),
    /// The enclave's directory is not there.
    #[error("enclave {enclave}: no directory {} (make it with `wheel-loader security create-enclave {} {enclave}`)", dir.display(), keystore.display())]
    NoEnclave {
        /// The enclave.
        enclave: String,
        /// The keystore.
        keystore: PathBuf,
        /// The directory looked for.
        dir: PathBuf,
    },
    /// A file of the enclave is missing.
    #[error("enclave {enclave}: {} is missing (an enclave holds {})", dir.join(file).display(), ENCLAVE_FILES.join(", "))]
    MissingFile {
        /// The enclave.
        enclave: String,
        /// Its directory.
        dir: PathBuf,
        /// The missing file.
        file: &'static str,
    },
    /// DDS refused the files (a bad certificate, signature or permission).
    #[error("enclave {enclave} ({}): DDS Security refused its files: {reason}", dir.display())]
    Refused {
        /// The enclave.
        enclave: String,
        /// Its directory.
        dir: PathBuf,
        /// RustDDS' reason.
        reason: String,
    },
}

/// How the participant is to be opened.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Plan {
    /// Unsecured (security off).
    Off,
    /// Secured with the files in `dir`.
    Secured {
        /// The enclave's name.
        enclave: String,
        /// Its directory.
        dir: PathBuf,
        /// What to do if DDS refuses the files.
        strategy: Strategy,
    },
    /// Unsecured although security is on (Permissive): why.
    Fallback(SecurityError),
}

impl SecurityEnv {
    /// The settings from the variables `var` gives (the environment: [`Self::from_env`]).
    pub fn from_vars(var: impl Fn(&str) -> Option<String>) -> Self {
        let set = |k: &str| var(k).filter(|v| !v.is_empty());
        Self {
            enable: var("ROS_SECURITY_ENABLE").as_deref() == Some("true"),
            enforce: var("ROS_SECURITY_STRATEGY").as_deref() == Some("Enforce"),
            keystore: set("ROS_SECURITY_KEYSTORE").map(PathBuf::from),
            enclave_override: set("ROS_SECURITY_ENCLAVE_OVERRIDE"),
        }
    }

    /// The settings of this process.
    pub fn from_env() -> Self {
        Self::from_vars(|k| std::env::var(k).ok())
    }

    /// Secured with `keystore`, Enforce, no override: a test's or tool's own participant.
    pub fn enforce(keystore: &Path) -> Self {
        Self {
            enable: true,
            enforce: true,
            keystore: Some(keystore.to_path_buf()),
            enclave_override: None,
        }
    }

    /// The strategy.
    pub fn strategy(&self) -> Strategy {
        if self.enforce {
            Strategy::Enforce
        } else {
            Strategy::Permissive
        }
    }

    /// The plan for a process whose enclave argument is `enclave` (`None`:
    /// `/`): an error only under Enforce.
    pub fn plan(&self, enclave: Option<&str>) -> Result<Plan, SecurityError> {
        if !self.enable {
            return Ok(Plan::Off);
        }
        match (self.locate(enclave), self.strategy()) {
            (Ok((enclave, dir)), strategy) => Ok(Plan::Secured {
                enclave,
                dir,
                strategy,
            }),
            (Err(e), Strategy::Enforce) => Err(e),
            (Err(e), Strategy::Permissive) => Ok(Plan::Fallback(e)),
        }
    }

    /// The enclave's name and its directory, with every file there.
    fn locate(&self, enclave: Option<&str>) -> Result<(String, PathBuf), SecurityError> {
        let keystore = self.keystore.clone().ok_or(SecurityError::NoKeystore)?;
        let name = self
            .enclave_override
            .as_deref()
            .or(enclave)
            .unwrap_or("/")
            .to_string();
        let dir = enclave_dir(&keystore, &name)?;
        if !dir.is_dir() {
            return Err(SecurityError::NoEnclave {
                enclave: name,
                keystore,
                dir,
            });
        }
        if let Some(file) = ENCLAVE_FILES.iter().find(|f| !dir.join(f).is_file()) {
            return Err(SecurityError::MissingFile {
                enclave: name,
                dir,
                file,
            });
        }
        Ok((name, dir))
    }
}

/// The directory of `enclave` in `keystore` (`/` is `enclaves/` itself).
pub fn enclave_dir(keystore: &Path, enclave: &str) -> Result<PathBuf, SecurityError> {
    if !crate::args::valid_namespace(enclave) {
        return Err(SecurityError::BadEnclave(enclave.into()));
    }
    let mut dir = keystore.join("enclaves");
    for part in enclave.split('/').filter(|p| !p.is_empty()) {
        dir.push(part);
    }
    Ok(dir)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> SecurityEnv {
        let m: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        SecurityEnv::from_vars(|k| m.get(k).cloned())
    }

    fn keystore(enclave: &str, files: &[&str]) -> PathBuf {
        let root = std::env::temp_dir().join(format!(
            "wl-sec-{}-{}",
            std::process::id(),
            enclave.replace('/', "_")
        ));
        let dir = enclave_dir(&root, enclave).unwrap();
        std::fs::create_dir_all(&dir).unwrap();
        for f in files {
            std::fs::write(dir.join(f), "x").unwrap();
        }
        root
    }

    #[test]
    fn the_variables_are_read_as_rcl_reads_them() {
        assert_eq!(env(&[]).plan(Some("/a")), Ok(Plan::Off));
        // Only the exact words count, as in rcl.
        assert!(!env(&[("ROS_SECURITY_ENABLE", "1")]).enable);
        assert!(!env(&[("ROS_SECURITY_ENABLE", "True")]).enable);
        let e = env(&[
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_STRATEGY", "enforce"),
        ]);
        assert_eq!(e.strategy(), Strategy::Permissive);
        assert!(matches!(
            e.plan(None),
            Ok(Plan::Fallback(SecurityError::NoKeystore))
        ));
        let e = env(&[
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_STRATEGY", "Enforce"),
            ("ROS_SECURITY_KEYSTORE", ""),
        ]);
        assert_eq!(e.plan(None), Err(SecurityError::NoKeystore));
    }

    #[test]
    fn the_enclave_is_the_override_else_the_argument_else_the_root() {
        let ks = keystore("/fleet/op", &ENCLAVE_FILES);
        let ks_s = ks.display().to_string();
        let base = [
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_STRATEGY", "Enforce"),
            ("ROS_SECURITY_KEYSTORE", ks_s.as_str()),
        ];
        match env(&base).plan(Some("/fleet/op")) {
            Ok(Plan::Secured { enclave, dir, .. }) => {
                assert_eq!(enclave, "/fleet/op");
                assert_eq!(dir, ks.join("enclaves/fleet/op"));
            }
            other => panic!("{other:?}"),
        }
        // The root enclave has no files here: Enforce refuses, naming the file.
        let e = env(&base).plan(None).unwrap_err();
        assert!(e.to_string().contains("cert.pem is missing"), "{e}");
        let mut over = base.to_vec();
        over.push(("ROS_SECURITY_ENCLAVE_OVERRIDE", "/fleet/op"));
        assert!(matches!(
            env(&over).plan(Some("/nope")),
            Ok(Plan::Secured { .. })
        ));
        let e = env(&base).plan(Some("/nope")).unwrap_err();
        assert!(
            e.to_string().contains("no directory") && e.to_string().contains("create-enclave"),
            "{e}"
        );
        assert!(matches!(
            env(&base).plan(Some("relative")),
            Err(SecurityError::BadEnclave(_))
        ));
        let _ = std::fs::remove_dir_all(ks);
    }

    #[test]
    fn permissive_runs_unsecured_when_a_file_is_missing() {
        let ks = keystore("/half", &ENCLAVE_FILES[..4]);
        let ks_s = ks.display().to_string();
        let p = env(&[
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_KEYSTORE", ks_s.as_str()),
        ])
        .plan(Some("/half"));
        match p {
            Ok(Plan::Fallback(SecurityError::MissingFile { file, .. })) => {
                assert_eq!(file, "governance.p7s")
            }
            other => panic!("{other:?}"),
        }
        let _ = std::fs::remove_dir_all(ks);
    }
}
