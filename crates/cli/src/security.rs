//! `wheel-loader security`: SROS2's keystore verbs without a ROS install.
//!
//! - `create-keystore DIR`: `public/ca.cert.pem` (a self-signed CA,
//!   `CN=sros2CA`, P-256) with `identity_ca.cert.pem` and
//!   `permissions_ca.cert.pem` linked to it, its key in `private/` (the same
//!   links), and `enclaves/governance.xml` signed into `governance.p7s`.
//! - `create-enclave DIR /name`: `enclaves/name/` with `cert.pem` (subject
//!   `CN=/name`, issued by the identity CA), `key.pem` (unencrypted
//!   PKCS#8), links to the CA certificates and the governance, and an
//!   allow-everything `permissions.xml`/`.p7s` (SROS2's default).
//! - `create-permission DIR /name POLICY.xml`: the enclave's permissions
//!   from its entry in an SROS2 policy file (the node set's is
//!   `config/security/policy.xml`), signed by the permissions CA.
//!
//! What DDS Security implementations accept, measured here (docs/safety.md
//! "DDS Security"): documents signed as S/MIME, detached, with `-text`
//! (`openssl smime -sign -text`); keys as unencrypted PKCS#8; subject
//! names as UTF8String (RustDDS compares them by DER with the permissions'
//! `subject_name`). Domain ids are `ROS_DOMAIN_ID`'s at the time (0 if
//! unset), as SROS2 does: a keystore for another domain needs new documents.

use anyhow::{bail, Context as _, Result};
use openssl::asn1::{Asn1Integer, Asn1Time, Asn1Type};
use openssl::bn::{BigNum, MsbOption};
use openssl::ec::{EcGroup, EcKey};
use openssl::hash::MessageDigest;
use openssl::nid::Nid;
use openssl::pkcs7::{Pkcs7, Pkcs7Flags};
use openssl::pkey::{PKey, Private};
use openssl::stack::Stack;
use openssl::x509::extension::BasicConstraints;
use openssl::x509::{X509Name, X509NameBuilder, X509};
use std::path::{Path, PathBuf};
use wl_node::policy::{self, Validity};

/// Arguments of `security`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    verb: Verb,
}

#[derive(clap::Subcommand)]
enum Verb {
    /// Make an SROS2 keystore: a CA (identity and permissions) and the signed governance.
    CreateKeystore {
        /// The keystore directory (made if missing).
        dir: PathBuf,
    },
    /// Make an enclave: its identity (certificate, key) and allow-all permissions.
    CreateEnclave {
        /// The keystore.
        dir: PathBuf,
        /// The enclave (`/operator`).
        name: String,
    },
    /// Replace an enclave's permissions by its entry in an SROS2 policy file.
    CreatePermission {
        /// The keystore.
        dir: PathBuf,
        /// The enclave.
        name: String,
        /// The policy (`config/security/policy.xml`).
        policy: PathBuf,
    },
    /// Make the keystore (if missing) and every enclave of a policy with its permissions (SROS2's `generate_artifacts -k DIR -p POLICY`).
    GenerateArtifacts {
        /// The keystore.
        dir: PathBuf,
        /// The policy (`config/security/policy.xml`).
        policy: PathBuf,
    },
    /// Print the node set's policy, generated from the topic table (what `config/security/policy.xml` holds).
    Policy {
        /// The machine's namespace (`launch --namespace`).
        #[arg(long, value_name = "NS", default_value = "/", value_parser = crate::launch::parse_namespace)]
        namespace: String,
    },
}

/// `wheel-loader security`.
pub fn run(a: &Args) -> Result<()> {
    let domain = wl_node::domain_id()?;
    match &a.verb {
        Verb::CreateKeystore { dir } => {
            create_keystore(dir, domain)?;
            eprintln!(
                "security: keystore {} (domain {domain}); add enclaves with `wheel-loader security create-enclave {} /NAME`",
                dir.display(),
                dir.display()
            );
        }
        Verb::CreateEnclave { dir, name } => {
            create_enclave(dir, name, domain)?;
            eprintln!(
                "security: enclave {name} in {} (allow-all permissions until create-permission)",
                dir.display()
            );
        }
        Verb::CreatePermission { dir, name, policy } => {
            create_permission(dir, name, policy, domain)?;
            eprintln!("security: permissions of {name} from {}", policy.display());
        }
        Verb::GenerateArtifacts { dir, policy } => {
            let made = generate_artifacts(dir, policy, domain)?;
            eprintln!(
                "security: keystore {} (domain {domain}) with enclaves {}",
                dir.display(),
                made.join(", ")
            );
        }
        Verb::Policy { namespace } => print!("{}", policy::node_set_policy_xml_in(namespace)),
    }
    Ok(())
}

const CA_NAME: &str = "sros2CA";
/// Certificates hold from a day before now (clocks that lag; SROS2 does
/// the same) for ten years.
const VALID_BEFORE_S: i64 = 86_400;
const VALID_DAYS: i64 = 3650;

fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    std::fs::write(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

fn write_key(path: &Path, key: &PKey<Private>) -> Result<()> {
    use std::os::unix::fs::PermissionsExt;
    write(path, &key.private_key_to_pem_pkcs8()?)?;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o600))
        .with_context(|| format!("cannot restrict {}", path.display()))
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))
}

/// A link `dst` → `target` (relative), replacing a file or link already there.
fn link(target: &Path, dst: &Path) -> Result<()> {
    if dst.symlink_metadata().is_ok() {
        std::fs::remove_file(dst).with_context(|| format!("cannot replace {}", dst.display()))?;
    }
    std::os::unix::fs::symlink(target, dst)
        .with_context(|| format!("cannot link {} -> {}", dst.display(), target.display()))
}

fn p256_key() -> Result<PKey<Private>> {
    let group = EcGroup::from_curve_name(Nid::X9_62_PRIME256V1)?;
    Ok(PKey::from_ec_key(EcKey::generate(&group)?)?)
}

fn common_name(cn: &str) -> Result<X509Name> {
    let mut b = X509NameBuilder::new()?;
    b.append_entry_by_nid_with_type(Nid::COMMONNAME, cn, Asn1Type::UTF8STRING)?;
    Ok(b.build())
}

fn serial() -> Result<Asn1Integer> {
    let mut bn = BigNum::new()?;
    bn.rand(159, MsbOption::MAYBE_ZERO, false)?;
    Ok(bn.to_asn1_integer()?)
}

fn now_s() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() as i64)
}

/// A certificate for `key` with subject `CN=cn`, signed by `issuer` (None: itself).
fn certificate(
    cn: &str,
    key: &PKey<Private>,
    issuer: Option<(&X509, &PKey<Private>)>,
) -> Result<X509> {
    let mut b = X509::builder()?;
    b.set_version(2)?;
    let serial = serial()?;
    b.set_serial_number(&serial)?;
    let subject = common_name(cn)?;
    b.set_subject_name(&subject)?;
    match issuer {
        Some((cert, _)) => b.set_issuer_name(cert.subject_name())?,
        None => b.set_issuer_name(&subject)?,
    }
    b.set_pubkey(key)?;
    let now = now_s();
    let (from, to) = (
        Asn1Time::from_unix(now - VALID_BEFORE_S)?,
        Asn1Time::from_unix(now + VALID_DAYS * 86_400)?,
    );
    b.set_not_before(&from)?;
    b.set_not_after(&to)?;
    let constraints = match issuer {
        None => BasicConstraints::new().critical().ca().pathlen(1).build()?,
        Some(_) => BasicConstraints::new().build()?,
    };
    b.append_extension(constraints)?;
    let signer = issuer.map_or(key, |(_, k)| k);
    b.sign(signer, MessageDigest::sha256())?;
    Ok(b.build())
}

/// `data` signed by `cert`/`key` as S/MIME, detached, text (`openssl smime -sign -text`).
fn smime_sign(cert: &X509, key: &PKey<Private>, data: &[u8]) -> Result<Vec<u8>> {
    let flags = Pkcs7Flags::DETACHED | Pkcs7Flags::TEXT;
    let no_extra_certs: Stack<X509> = Stack::new()?;
    let p7 = Pkcs7::sign(cert, key, &no_extra_certs, data, flags)?;
    Ok(p7.to_smime(data, flags)?)
}

fn load_ca(keystore: &Path, which: &str) -> Result<(X509, PKey<Private>)> {
    let cert = X509::from_pem(&read(
        &keystore.join(format!("public/{which}_ca.cert.pem")),
    )?)
    .with_context(|| format!("{}: bad {which} CA certificate", keystore.display()))?;
    let key = PKey::private_key_from_pem(&read(
        &keystore.join(format!("private/{which}_ca.key.pem")),
    )?)
    .with_context(|| format!("{}: bad {which} CA key", keystore.display()))?;
    Ok((cert, key))
}

fn sign_file(keystore: &Path, xml: &Path, p7s: &Path) -> Result<()> {
    let (cert, key) = load_ca(keystore, "permissions")?;
    write(p7s, &smime_sign(&cert, &key, &read(xml)?)?)
}

/// The files that make a directory a keystore (SROS2's test).
const KEYSTORE_FILES: [&str; 5] = [
    "public/permissions_ca.cert.pem",
    "public/identity_ca.cert.pem",
    "private/permissions_ca.key.pem",
    "private/identity_ca.key.pem",
    "enclaves/governance.p7s",
];

fn is_keystore(dir: &Path) -> bool {
    KEYSTORE_FILES.iter().all(|f| dir.join(f).is_file())
}

/// `security create-keystore DIR`.
pub fn create_keystore(dir: &Path, domain: u16) -> Result<()> {
    if is_keystore(dir) {
        bail!("{} is a keystore already", dir.display());
    }
    for sub in ["public", "private", "enclaves"] {
        let d = dir.join(sub);
        std::fs::create_dir_all(&d).with_context(|| format!("cannot make {}", d.display()))?;
    }
    let key = p256_key()?;
    let cert = certificate(CA_NAME, &key, None)?;
    write_key(&dir.join("private/ca.key.pem"), &key)?;
    write(&dir.join("public/ca.cert.pem"), &cert.to_pem()?)?;
    for which in ["identity", "permissions"] {
        link(
            Path::new("ca.cert.pem"),
            &dir.join(format!("public/{which}_ca.cert.pem")),
        )?;
        link(
            Path::new("ca.key.pem"),
            &dir.join(format!("private/{which}_ca.key.pem")),
        )?;
    }
    let gov = dir.join("enclaves/governance.xml");
    write(&gov, policy::governance_xml(domain).as_bytes())?;
    sign_file(dir, &gov, &dir.join("enclaves/governance.p7s"))
}

fn keystore(dir: &Path) -> Result<()> {
    if !is_keystore(dir) {
        bail!(
            "{} is not a keystore (it needs {}; make one with `wheel-loader security create-keystore {}`)",
            dir.display(),
            KEYSTORE_FILES.join(", "),
            dir.display()
        );
    }
    Ok(())
}

/// ISO 8601 (`2026-12-17T00:00:00`) of `t` seconds after the epoch (UTC).
fn iso(t: i64) -> String {
    // Howard Hinnant's days-to-civil.
    let (days, secs) = (t.div_euclid(86_400), t.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

/// The validity of the enclave's certificate, for its permissions.
fn validity(cert: &X509) -> Result<Validity> {
    let epoch = Asn1Time::from_unix(0)?;
    let secs = |t: &openssl::asn1::Asn1TimeRef| -> Result<i64> {
        let d = epoch.diff(t)?;
        Ok(i64::from(d.days) * 86_400 + i64::from(d.secs))
    };
    Ok(Validity {
        not_before: iso(secs(cert.not_before())?),
        not_after: iso(secs(cert.not_after())?),
    })
}

fn enclave_dir(dir: &Path, name: &str) -> Result<PathBuf> {
    Ok(wl_node::security::enclave_dir(dir, name)?)
}

/// Writes and signs the permissions of `enclave` into its directory.
fn write_permissions(dir: &Path, enclave: &policy::Enclave, domain: u16) -> Result<()> {
    let key_dir = enclave_dir(dir, &enclave.path)?;
    let cert_path = key_dir.join("cert.pem");
    let cert = X509::from_pem(&read(&cert_path)?)
        .with_context(|| format!("{}: not a certificate", cert_path.display()))?;
    let xml = key_dir.join("permissions.xml");
    write(
        &xml,
        policy::permissions_xml(enclave, domain, &validity(&cert)?).as_bytes(),
    )?;
    sign_file(dir, &xml, &key_dir.join("permissions.p7s"))
}

/// `security create-enclave DIR /name`.
pub fn create_enclave(dir: &Path, name: &str, domain: u16) -> Result<()> {
    keystore(dir)?;
    let key_dir = enclave_dir(dir, name)?;
    if name == "/" {
        bail!("the root enclave / is the keystore's enclaves/ directory itself: name one, such as /operator");
    }
    std::fs::create_dir_all(&key_dir)
        .with_context(|| format!("cannot make {}", key_dir.display()))?;
    let depth = name.split('/').filter(|p| !p.is_empty()).count();
    let up = "../".repeat(depth);
    for cert in ["identity_ca.cert.pem", "permissions_ca.cert.pem"] {
        link(
            &PathBuf::from(format!("{up}../public/{cert}")),
            &key_dir.join(cert),
        )?;
    }
    link(
        &PathBuf::from(format!("{up}governance.p7s")),
        &key_dir.join("governance.p7s"),
    )?;
    let (cert_path, key_path) = (key_dir.join("cert.pem"), key_dir.join("key.pem"));
    if !cert_path.is_file() || !key_path.is_file() {
        let (ca_cert, ca_key) = load_ca(dir, "identity")?;
        let key = p256_key()?;
        let cert = certificate(name, &key, Some((&ca_cert, &ca_key)))?;
        write_key(&key_path, &key)?;
        write(&cert_path, &cert.to_pem()?)?;
    }
    write_permissions(dir, &policy::allow_all(name), domain)
}

/// `security create-permission DIR /name POLICY.xml`.
pub fn create_permission(dir: &Path, name: &str, policy_file: &Path, domain: u16) -> Result<()> {
    keystore(dir)?;
    let key_dir = enclave_dir(dir, name)?;
    if !key_dir.join("cert.pem").is_file() {
        bail!(
            "enclave {name} has no identity in {} (first `wheel-loader security create-enclave {} {name}`)",
            key_dir.display(),
            dir.display()
        );
    }
    let file = policy_file.display().to_string();
    let text =
        std::fs::read_to_string(policy_file).with_context(|| format!("cannot read {file}"))?;
    let enclave = policy::find_enclave(&policy::parse_policy(&text, &file)?, name, &file)?;
    write_permissions(dir, &enclave, domain)
}

/// `security generate-artifacts DIR POLICY.xml`: the enclaves made.
pub fn generate_artifacts(dir: &Path, policy_file: &Path, domain: u16) -> Result<Vec<String>> {
    let file = policy_file.display().to_string();
    let text =
        std::fs::read_to_string(policy_file).with_context(|| format!("cannot read {file}"))?;
    let enclaves = policy::parse_policy(&text, &file)?;
    if !is_keystore(dir) {
        create_keystore(dir, domain)?;
    }
    let mut made = Vec::new();
    for e in &enclaves {
        create_enclave(dir, &e.path, domain)?;
        write_permissions(dir, e, domain)?;
        made.push(e.path.clone());
    }
    Ok(made)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_dates_are_utc_calendar_dates() {
        assert_eq!(iso(0), "1970-01-01T00:00:00");
        assert_eq!(iso(951_782_400), "2000-02-29T00:00:00");
        assert_eq!(iso(1_797_551_999), "2026-12-17T23:59:59");
    }
}
