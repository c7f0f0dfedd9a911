//! Which remote endpoints each of our writers and readers has matched, kept
//! from the participant's discovery events.
//!
//! ros2-client's spinner keeps the same books (for
//! `Publisher::get_subscription_count` and friends), but it also creates a
//! `/clock` reader of type `builtin_interfaces/msg/Time` that no option turns
//! off: every node would advertise a wrongly typed `/clock` reader, which a
//! real ROS 2 `/clock` publisher never matches and which makes RustDDS log
//! `Inconsistent topic update` wherever the right type meets it
//! (docs/dev/ros2-client-notes.md, "Simulated time"). So the nodes run this
//! watcher instead of the spinner; nothing else of the spinner is used
//! (parameter services are served by [`crate::param_services`], `/clock` by
//! [`crate::clock`]).

use futures::StreamExt;
use ros2_client::dds::rustdds::{
    DomainParticipant, DomainParticipantStatusEvent, StatusEvented, GUID,
};
use ros2_client::{Publisher, Subscription};
use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Arc, Mutex, MutexGuard};

#[derive(Default)]
struct Books {
    /// Our writer → the remote readers it matched.
    writers: BTreeMap<GUID, BTreeSet<GUID>>,
    /// Our reader → the remote writers it matched.
    readers: BTreeMap<GUID, BTreeSet<GUID>>,
    /// Remote writers discovery reported gone since the last take (at
    /// most [`MAX_LOST`]).
    lost_writers: Vec<GUID>,
    /// Participants discovery has announced (our own too) and not lost,
    /// by their GUIDs (whose prefix their endpoints share).
    participants: BTreeSet<GUID>,
}

/// Lost writers kept between two takes (more are dropped: a lock then
/// hands over by silence instead).
const MAX_LOST: usize = 256;

/// The matches of one participant's endpoints (cheap to clone, shared with
/// the watcher task).
#[derive(Clone, Default)]
pub struct Graph(Arc<Mutex<Books>>);

impl Graph {
    fn books(&self) -> MutexGuard<'_, Books> {
        // The books stay consistent even if a holder panicked mid-update.
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// How many (QoS-compatible) readers `p` has matched.
    pub fn subscription_count<M: serde::Serialize>(&self, p: &Publisher<M>) -> usize {
        self.books().writers.get(&p.guid()).map_or(0, BTreeSet::len)
    }

    /// How many readers the participant's writer `guid` has matched (a
    /// writer made without ros2-client's node, e.g. a `StampedWriter`).
    pub fn writer_matches(&self, guid: ros2_client::dds::rustdds::GUID) -> usize {
        self.books().writers.get(&guid).map_or(0, BTreeSet::len)
    }

    /// How many (QoS-compatible) writers `s` has matched.
    pub fn publisher_count<M: 'static>(&self, s: &Subscription<M>) -> usize {
        self.books().readers.get(&s.guid()).map_or(0, BTreeSet::len)
    }

    /// The remote writers reported gone since the last call, as the cores
    /// name writers (the locks of their inputs hand over at once).
    pub fn take_lost_writers(&self) -> Vec<wl_node_core::SourceId> {
        std::mem::take(&mut self.books().lost_writers)
            .into_iter()
            .map(|g| wl_node_core::SourceId(Some(ros2_client::Gid::from(g).to_bytes16())))
            .collect()
    }

    /// The participants discovered on the domain and not lost since (this
    /// one's own included): what has answered, whether or not its
    /// endpoints are known yet.
    pub fn participants(&self) -> Vec<GUID> {
        self.books().participants.iter().copied().collect()
    }

    fn apply(&self, event: &DomainParticipantStatusEvent) {
        use DomainParticipantStatusEvent as E;
        let mut b = self.books();
        match event {
            E::RemoteReaderMatched {
                local_writer,
                remote_reader,
            } => {
                b.writers
                    .entry(*local_writer)
                    .or_default()
                    .insert(*remote_reader);
            }
            E::RemoteWriterMatched {
                local_reader,
                remote_writer,
            } => {
                b.readers
                    .entry(*local_reader)
                    .or_default()
                    .insert(*remote_writer);
            }
            E::ReaderLost { guid, .. } => b.writers.values_mut().for_each(|s| {
                s.remove(guid);
            }),
            E::WriterLost { guid, .. } => {
                b.readers.values_mut().for_each(|s| {
                    s.remove(guid);
                });
                if b.lost_writers.len() < MAX_LOST {
                    b.lost_writers.push(*guid);
                }
            }
            // A participant gone (disposed, or its lease ran out): every
            // writer of it our readers matched.
            E::ParticipantDiscovered { dpd } => {
                b.participants.insert(dpd.guid);
            }
            E::ParticipantLost { id, .. } => {
                b.participants.retain(|g| g.prefix != *id);
                let gone: BTreeSet<GUID> = b
                    .readers
                    .values()
                    .flatten()
                    .filter(|g| g.prefix == *id)
                    .copied()
                    .collect();
                for s in b.readers.values_mut() {
                    s.retain(|g| g.prefix != *id);
                }
                for g in gone {
                    if b.lost_writers.len() < MAX_LOST {
                        b.lost_writers.push(g);
                    }
                }
            }
            _ => {}
        }
    }

    /// Keeps the books from `dp`'s status events until the participant's
    /// event stream ends or the task is aborted. The participant buffers its
    /// events (2048), so matches made before this starts are not missed.
    pub(crate) async fn watch(self, dp: DomainParticipant) {
        let listener = dp.status_listener();
        let mut events = listener.as_async_status_stream();
        while let Some(e) = events.next().await {
            self.apply(&e);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ros2_client::dds::rustdds::LostReason;

    fn guid(n: u8) -> GUID {
        GUID::from_bytes([n; 16])
    }

    #[test]
    fn matches_are_counted_per_endpoint_and_dropped_when_the_peer_goes() {
        let g = Graph::default();
        let (w, r, peer_r1, peer_r2, peer_w) = (guid(1), guid(2), guid(3), guid(4), guid(5));
        for remote_reader in [peer_r1, peer_r2, peer_r1] {
            g.apply(&DomainParticipantStatusEvent::RemoteReaderMatched {
                local_writer: w,
                remote_reader,
            });
        }
        g.apply(&DomainParticipantStatusEvent::RemoteWriterMatched {
            local_reader: r,
            remote_writer: peer_w,
        });
        assert_eq!(g.books().writers[&w].len(), 2);
        assert_eq!(g.books().readers[&r].len(), 1);
        g.apply(&DomainParticipantStatusEvent::ReaderLost {
            guid: peer_r1,
            reason: LostReason::Disposed,
        });
        g.apply(&DomainParticipantStatusEvent::WriterLost {
            guid: peer_w,
            reason: LostReason::Disposed,
        });
        assert_eq!(g.books().writers[&w].len(), 1);
        assert!(g.books().readers[&r].is_empty());
        let lost = g.take_lost_writers();
        assert_eq!(lost, vec![wl_node_core::SourceId(Some([5; 16]))]);
        assert!(g.take_lost_writers().is_empty());
    }
}
