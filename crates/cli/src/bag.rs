//! rosbag2 bags: writing one in MCAP storage (as `ros2 bag record -s mcap`
//! of Jazzy lays it out) and reading any in MCAP or sqlite3 storage.
//!
//! Written:
//! - `DIR/DIR_0.mcap`: profile `ros2`; one schema per type (encoding
//!   `ros2msg`, the full definition from `wl_msgs::definitions`), one channel
//!   per topic (encoding `cdr`, metadata `offered_qos_profiles` and
//!   `topic_type_hash`), messages with log time = publish time = receive time;
//!   zstd-compressed chunks of at most 1 MiB, and every second the open chunk
//!   is closed and flushed to disk, so a killed writer loses at most the last
//!   second: everything before it is complete chunks, readable by a linear
//!   reader (`mcap recover` rewrites such a file with a summary; [`read`]
//!   reads it as it is).
//! - `DIR/metadata.yaml`: rosbag2 version 9, rewritten (atomically) at every
//!   flush and at the end, so it exists even after a kill.

use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use wl_msgs::topics::{Durability, Topic};

/// One topic of a bag being written.
struct Channel {
    topic: Topic,
    /// The topic's name in the recorded namespace (`/loader1/odom`).
    name: String,
    id: u16,
    count: u64,
}

/// A rosbag2 bag in MCAP storage being written.
pub struct BagWriter {
    dir: PathBuf,
    file_name: String,
    mcap: mcap::Writer<BufWriter<File>>,
    channels: Vec<Channel>,
    first_ns: Option<u64>,
    last_ns: u64,
    last_flush: Instant,
}

/// How often the open chunk is closed and written out.
const FLUSH_EVERY: Duration = Duration::from_secs(1);

/// The QoS one writer of `t` offers (rosbag2 v9 form: one block list of maps).
fn offered_qos_yaml(t: &Topic, indent: &str) -> String {
    let q = t.qos;
    // RMW's "infinite" durations, as rosbag2 writes them for the defaults.
    let inf = "{sec: 9223372036, nsec: 854775807}";
    format!(
        "{indent}- history: keep_last\n{indent}  depth: {}\n{indent}  reliability: reliable\n{indent}  durability: {}\n\
         {indent}  deadline: {inf}\n{indent}  lifespan: {inf}\n{indent}  liveliness: automatic\n\
         {indent}  liveliness_lease_duration: {inf}\n{indent}  avoid_ros_namespace_conventions: false\n",
        q.depth,
        match q.durability {
            Durability::Volatile => "volatile",
            Durability::TransientLocal => "transient_local",
        }
    )
}

impl BagWriter {
    /// Creates `dir` (which must not exist yet, as with `ros2 bag record -o`)
    /// and the bag for `topics` in namespace `ns` (`/` or `/loader1`).
    pub fn create(dir: &Path, topics: &[Topic], ns: &str) -> Result<Self> {
        if dir.exists() {
            bail!(
                "{} already exists (a bag goes into a new directory)",
                dir.display()
            );
        }
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let base = dir
            .file_name()
            .and_then(|n| n.to_str())
            .context("the bag directory needs a name")?;
        let file_name = format!("{base}_0.mcap");
        let path = dir.join(&file_name);
        let file =
            File::create(&path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut mcap = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("wheel-loader record ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(1 << 20))
            .create(BufWriter::new(file))
            .with_context(|| format!("cannot start {}", path.display()))?;
        let mut schemas: BTreeMap<String, u16> = BTreeMap::new();
        let mut channels = Vec::new();
        for t in topics {
            let ty = t.ros_type();
            let def = wl_msgs::definitions::full_definition(&ty)
                .with_context(|| format!("no message definition for {ty}"))?;
            let hash = wl_msgs::definitions::rihs01(&ty)
                .with_context(|| format!("no type hash for {ty}"))?;
            let schema = match schemas.get(&ty) {
                Some(id) => *id,
                None => {
                    let id = mcap.add_schema(&ty, "ros2msg", def.as_bytes())?;
                    schemas.insert(ty.clone(), id);
                    id
                }
            };
            let meta = BTreeMap::from([
                ("offered_qos_profiles".to_string(), offered_qos_yaml(t, "")),
                ("topic_type_hash".to_string(), hash.to_string()),
            ]);
            let name = t.in_namespace(ns);
            let id = mcap.add_channel(schema, &name, "cdr", &meta)?;
            channels.push(Channel {
                topic: *t,
                name,
                id,
                count: 0,
            });
        }
        let mut w = Self {
            dir: dir.to_path_buf(),
            file_name,
            mcap,
            channels,
            first_ns: None,
            last_ns: 0,
            last_flush: Instant::now(),
        };
        w.flush()?;
        Ok(w)
    }

    /// Writes one serialized message (CDR with its encapsulation header) of
    /// topic number `index` (in the order given to [`Self::create`]).
    pub fn write(&mut self, index: usize, time_ns: u64, data: &[u8]) -> Result<()> {
        let ch = self.channels.get_mut(index).context("no such channel")?;
        self.mcap.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: ch.id,
                sequence: 0,
                log_time: time_ns,
                publish_time: time_ns,
            },
            data,
        )?;
        ch.count += 1;
        self.first_ns = Some(self.first_ns.map_or(time_ns, |f| f.min(time_ns)));
        self.last_ns = self.last_ns.max(time_ns);
        if self.last_flush.elapsed() >= FLUSH_EVERY {
            self.flush()?;
        }
        Ok(())
    }

    /// Closes the open chunk, writes it out and rewrites metadata.yaml.
    pub fn flush(&mut self) -> Result<()> {
        self.mcap.flush().context("cannot flush the bag")?;
        self.last_flush = Instant::now();
        self.write_metadata()
    }

    /// Messages written per topic.
    pub fn counts(&self) -> Vec<(String, u64)> {
        self.channels
            .iter()
            .map(|c| (c.name.clone(), c.count))
            .collect()
    }

    /// Writes the summary and footer and the final metadata.yaml.
    pub fn finish(mut self) -> Result<()> {
        self.mcap.finish().context("cannot finish the bag")?;
        self.write_metadata()
    }

    fn write_metadata(&self) -> Result<()> {
        let start = self.first_ns.unwrap_or(0);
        let duration = self.last_ns.saturating_sub(start);
        let total: u64 = self.channels.iter().map(|c| c.count).sum();
        let mut y = String::from(
            "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n",
        );
        y += &format!(
            "  duration:\n    nanoseconds: {duration}\n  starting_time:\n    nanoseconds_since_epoch: {start}\n  message_count: {total}\n  topics_with_message_count:\n"
        );
        for c in &self.channels {
            let ty = c.topic.ros_type();
            y += &format!(
                "    - topic_metadata:\n        name: {}\n        type: {ty}\n        serialization_format: cdr\n        offered_qos_profiles:\n{}        type_description_hash: {}\n      message_count: {}\n",
                c.name,
                offered_qos_yaml(&c.topic, "          "),
                wl_msgs::definitions::rihs01(&ty).unwrap_or(""),
                c.count
            );
        }
        y += &format!(
            "  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n    - {f}\n  files:\n    - path: {f}\n      starting_time:\n        nanoseconds_since_epoch: {start}\n      duration:\n        nanoseconds: {duration}\n      message_count: {total}\n  custom_data: {{}}\n  ros_distro: jazzy\n",
            f = self.file_name
        );
        let tmp = self.dir.join(".metadata.yaml.tmp");
        let path = self.dir.join("metadata.yaml");
        std::fs::write(&tmp, y).with_context(|| format!("cannot write {}", tmp.display()))?;
        std::fs::rename(&tmp, &path).with_context(|| format!("cannot write {}", path.display()))
    }
}

/// One message read from a bag.
pub struct BagMessage {
    /// Topic name.
    pub topic: String,
    /// Log (receive) time, ns since the epoch.
    pub time_ns: u64,
    /// CDR bytes with the 4-byte encapsulation header.
    pub data: Vec<u8>,
}

/// What was read, and whether the file ended early.
pub struct BagContents {
    /// Every message, in file order.
    pub messages: Vec<BagMessage>,
    /// Why reading stopped before the end (a truncated MCAP file), if it did.
    pub truncated: Option<String>,
}

/// Reads every message of a rosbag2 directory (or a single `.mcap`/`.db3`
/// file): MCAP storage linearly (so a file cut short by a killed writer is
/// read up to its last complete chunk), sqlite3 storage by SQL.
pub fn read(path: &Path, topics: &[&str]) -> Result<BagContents> {
    let files: Vec<PathBuf> = if path.is_dir() {
        let mut v: Vec<PathBuf> = std::fs::read_dir(path)
            .with_context(|| format!("cannot read {}", path.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("mcap" | "db3")))
            .collect();
        v.sort();
        v
    } else {
        vec![path.to_path_buf()]
    };
    if files.is_empty() {
        bail!(
            "{}: no .mcap or .db3 file (not a rosbag2 bag)",
            path.display()
        );
    }
    let mut out = BagContents {
        messages: Vec::new(),
        truncated: None,
    };
    let wanted = |t: &str| topics.is_empty() || topics.contains(&t);
    for f in files {
        match f.extension().and_then(|e| e.to_str()) {
            Some("db3") => read_sqlite(&f, &wanted, &mut out.messages)?,
            _ => {
                if let Some(why) = read_mcap(&f, &wanted, &mut out.messages)? {
                    out.truncated = Some(why);
                }
            }
        }
    }
    Ok(out)
}

fn read_mcap(
    f: &Path,
    wanted: &dyn Fn(&str) -> bool,
    out: &mut Vec<BagMessage>,
) -> Result<Option<String>> {
    let buf = std::fs::read(f).with_context(|| format!("cannot read {}", f.display()))?;
    let stream =
        mcap::MessageStream::new_with_options(&buf, mcap::read::Options::IgnoreEndMagic.into())
            .with_context(|| format!("{}: not an MCAP file", f.display()))?;
    let mut ended_early = (!buf.ends_with(mcap::MAGIC))
        .then(|| format!("{}: no footer (the writer did not finish)", f.display()));
    for m in stream {
        match m {
            Ok(m) => {
                if wanted(&m.channel.topic) {
                    out.push(BagMessage {
                        topic: m.channel.topic.clone(),
                        time_ns: m.log_time,
                        data: m.data.into_owned(),
                    });
                }
            }
            Err(e) => {
                ended_early = Some(format!("{}: {e}", f.display()));
                break;
            }
        }
    }
    Ok(ended_early)
}

fn read_sqlite(f: &Path, wanted: &dyn Fn(&str) -> bool, out: &mut Vec<BagMessage>) -> Result<()> {
    let db = rusqlite::Connection::open_with_flags(f, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
        .with_context(|| format!("cannot open {}", f.display()))?;
    let mut q = db
        .prepare("SELECT topics.name, messages.timestamp, messages.data FROM messages JOIN topics ON messages.topic_id = topics.id ORDER BY messages.timestamp")
        .with_context(|| format!("{}: not a rosbag2 sqlite3 file", f.display()))?;
    let rows = q.query_map([], |r| {
        Ok((
            r.get::<_, String>(0)?,
            r.get::<_, i64>(1)?,
            r.get::<_, Vec<u8>>(2)?,
        ))
    })?;
    for row in rows {
        let (topic, t, data) = row.with_context(|| format!("{}: bad row", f.display()))?;
        if wanted(&topic) {
            out.push(BagMessage {
                topic,
                time_ns: u64::try_from(t).unwrap_or(0),
                data,
            });
        }
    }
    Ok(())
}

/// Decodes a CDR message (little or big endian, by its encapsulation header).
pub fn decode<M: serde::de::DeserializeOwned>(data: &[u8]) -> Result<M> {
    use byteorder::{BigEndian, LittleEndian};
    let (head, body) = data
        .split_at_checked(4)
        .context("message shorter than its CDR header")?;
    let m = match head[1] {
        1 => cdr_encoding::from_bytes::<M, LittleEndian>(body).map(|(m, _)| m),
        0 => cdr_encoding::from_bytes::<M, BigEndian>(body).map(|(m, _)| m),
        k => bail!("CDR representation {k} is not plain CDR (XCDR1)"),
    };
    m.map_err(|e| anyhow::anyhow!("cannot decode: {e}"))
}

/// Serializes a message as rmw puts it on the wire: little-endian XCDR1
/// with its encapsulation header (`00 01 00 00`).
pub fn encode<M: serde::Serialize>(m: &M) -> Result<Vec<u8>> {
    let mut v = vec![0, 1, 0, 0];
    v.extend(
        cdr_encoding::to_vec::<M, byteorder::LittleEndian>(m)
            .map_err(|e| anyhow::anyhow!("cannot encode: {e}"))?,
    );
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wl_msgs::geometry_msgs::{Twist, Vector3};
    use wl_msgs::topics::{CMD_VEL, ODOM};

    fn fresh_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("wl-bag-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn twist(x: f64) -> Twist {
        Twist {
            linear: Vector3::new(x, 0.0, 0.0),
            angular: Vector3::default(),
        }
    }

    #[test]
    fn a_written_bag_reads_back_and_a_cut_one_up_to_its_last_chunk() -> Result<()> {
        let dir = fresh_dir("rw");
        let file = dir.join(format!(
            "{}_0.mcap",
            dir.file_name().and_then(|n| n.to_str()).unwrap_or("")
        ));
        let mut w = BagWriter::create(&dir, &[CMD_VEL, ODOM], "/")?;
        let mut flushed_len = 0;
        for i in 0..100u32 {
            w.write(0, 1_000 + u64::from(i), &encode(&twist(f64::from(i)))?)?;
            if i == 59 {
                w.flush()?; // a chunk boundary, as every second while recording
                flushed_len = std::fs::metadata(&file)?.len() as usize;
            }
        }
        let meta = std::fs::read_to_string(dir.join("metadata.yaml"))?;
        assert!(meta.contains("message_count: 60"), "{meta}"); // rewritten at the flush
        w.finish()?;
        let meta = std::fs::read_to_string(dir.join("metadata.yaml"))?;
        assert!(meta.contains("storage_identifier: mcap") && meta.contains("version: 9"));
        assert!(meta.contains("name: /cmd_vel") && meta.contains("message_count: 100"));
        assert!(
            meta.contains(wl_msgs::definitions::rihs01("geometry_msgs/msg/Twist").unwrap_or("?"))
        );

        let all = read(&dir, &[])?;
        assert!(all.truncated.is_none());
        assert_eq!(all.messages.len(), 100);
        let last: Twist = decode(&all.messages[99].data)?;
        assert_eq!(last, twist(99.0));
        assert_eq!(all.messages[99].time_ns, 1_099);
        assert!(read(&dir, &["/odom"])?.messages.is_empty());

        // A writer killed in the second chunk: the file stops part-way into it.
        let bytes = std::fs::read(&file)?;
        let cut = fresh_dir("cut");
        std::fs::create_dir_all(&cut)?;
        std::fs::write(cut.join("cut.mcap"), &bytes[..flushed_len + 20])?;
        let some = read(&cut, &[])?;
        assert!(some.truncated.is_some());
        assert_eq!(some.messages.len(), 60);
        let last: Twist = decode(&some.messages[59].data)?;
        assert_eq!(last, twist(59.0));
        let _ = std::fs::remove_dir_all(&dir);
        let _ = std::fs::remove_dir_all(&cut);
        Ok(())
    }

    #[test]
    fn a_bag_goes_into_a_new_directory() {
        let dir = fresh_dir("exists");
        let _ = std::fs::create_dir_all(&dir);
        let e = BagWriter::create(&dir, &[CMD_VEL], "/")
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("already exists"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
