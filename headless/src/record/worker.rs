//! A writer thread: the jobs of one stream (samples to encode and write) done in the
//! order they were given, off the simulation's thread, fed through a bounded channel.
//!
//! Jobs go in batches of [`BATCH`] (one channel message and at most one wake-up per
//! batch); at most [`BATCHES_QUEUED`] batches wait, so the simulation waits only when the
//! thread has fallen that far behind and memory stays bounded. One consumer taking the
//! jobs in order makes the files' bytes independent of the timing. The thread stops at
//! its work's first error; the next [`Worker::push`] says so, and [`Worker::finish`]
//! hands back the error, or the state once every job is done. A panic on the thread
//! becomes [`Stopped::Panicked`], not a panic of the caller.

use std::sync::mpsc::{sync_channel, SyncSender};
use std::thread::JoinHandle;

/// Jobs per channel message.
pub(crate) const BATCH: usize = 64;
/// Batches waiting at most (so at most `BATCH · BATCHES_QUEUED` jobs in flight).
pub(crate) const BATCHES_QUEUED: usize = 64;

enum Message<J> {
    Jobs(Vec<J>),
    /// Answered once every job before it is done.
    Sync(SyncSender<()>),
}

/// Why a worker's thread stopped before its jobs were done.
#[derive(Debug)]
pub(crate) enum Stopped<E> {
    /// The work failed.
    Failed(E),
    /// The thread panicked (the panic's message), or could not be joined.
    Panicked(String),
}

/// The thread doing jobs `J` on a state `S` (returned by [`Worker::finish`]).
pub(crate) struct Worker<J: Send + 'static, S: Send + 'static, E: Send + 'static> {
    sender: Option<SyncSender<Message<J>>>,
    handle: Option<JoinHandle<Result<S, E>>>,
    batch: Vec<J>,
}

impl<J: Send + 'static, S: Send + 'static, E: Send + 'static> std::fmt::Debug for Worker<J, S, E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Worker")
            .field("queued", &self.batch.len())
            .field("running", &self.sender.is_some())
            .finish()
    }
}

impl<J: Send + 'static, S: Send + 'static, E: Send + 'static> Worker<J, S, E> {
    /// Starts thread `name` doing `work(&mut state, job)` for every job pushed.
    pub(crate) fn spawn(
        name: &str,
        state: S,
        mut work: impl FnMut(&mut S, J) -> Result<(), E> + Send + 'static,
    ) -> std::io::Result<Self> {
        let (sender, receiver) = sync_channel::<Message<J>>(BATCHES_QUEUED);
        let handle = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                let mut state = state;
                for message in receiver {
                    match message {
                        Message::Jobs(jobs) => {
                            for job in jobs {
                                work(&mut state, job)?;
                            }
                        }
                        Message::Sync(done) => {
                            let _ = done.send(());
                        }
                    }
                }
                Ok(state)
            })?;
        Ok(Self {
            sender: Some(sender),
            handle: Some(handle),
            batch: Vec::with_capacity(BATCH),
        })
    }

    /// Queues a job (waiting if the thread is far behind); false when the thread has
    /// stopped ([`Worker::finish`] says why).
    pub(crate) fn push(&mut self, job: J) -> bool {
        self.batch.push(job);
        self.batch.len() < BATCH || self.send_batch()
    }

    fn send_batch(&mut self) -> bool {
        let Some(sender) = &self.sender else {
            return false;
        };
        if self.batch.is_empty() {
            return true;
        }
        let jobs = std::mem::replace(&mut self.batch, Vec::with_capacity(BATCH));
        sender.send(Message::Jobs(jobs)).is_ok()
    }

    /// Waits until every job pushed so far is done; false when the thread has stopped.
    pub(crate) fn sync(&mut self) -> bool {
        if !self.send_batch() {
            return false;
        }
        let Some(sender) = &self.sender else {
            return false;
        };
        let (done, wait) = sync_channel(1);
        sender.send(Message::Sync(done)).is_ok() && wait.recv().is_ok()
    }

    /// Does the jobs still queued, ends the thread and returns its state, or why it
    /// stopped.
    pub(crate) fn finish(mut self) -> Result<S, Stopped<E>> {
        let sent = self.send_batch();
        self.sender = None;
        let Some(handle) = self.handle.take() else {
            return Err(Stopped::Panicked("the writer thread is gone".into()));
        };
        match handle.join() {
            Ok(Ok(state)) if sent => Ok(state),
            Ok(Ok(_)) => Err(Stopped::Panicked(
                "the writer thread stopped before its last jobs".into(),
            )),
            Ok(Err(e)) => Err(Stopped::Failed(e)),
            Err(payload) => {
                let what = payload
                    .downcast_ref::<&str>()
                    .map(|s| (*s).to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "no message".into());
                Err(Stopped::Panicked(format!(
                    "the writer thread panicked: {what}"
                )))
            }
        }
    }
}

impl<J: Send + 'static, S: Send + 'static, E: Send + 'static> Drop for Worker<J, S, E> {
    /// A worker dropped without [`Worker::finish`] still does its queued jobs and ends
    /// its thread before the caller goes on (its state is dropped on the thread).
    fn drop(&mut self) {
        let _ = self.send_batch();
        self.sender = None;
        if let Some(handle) = self.handle.take() {
            let _ = handle.join();
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn jobs_are_done_in_order_and_the_state_comes_back() {
        let mut w = Worker::spawn("test", Vec::new(), |v: &mut Vec<u32>, j: u32| {
            v.push(j);
            Ok::<(), String>(())
        })
        .unwrap();
        for j in 0..10_000 {
            assert!(w.push(j));
            if j == 5000 {
                assert!(w.sync());
            }
        }
        let v = w.finish().unwrap();
        assert_eq!(v, (0..10_000).collect::<Vec<_>>());
    }

    #[test]
    fn the_first_error_stops_the_thread_and_is_returned() {
        let mut w = Worker::spawn("test", 0u32, |n: &mut u32, j: u32| {
            *n += 1;
            if j == 100 {
                Err(format!("job {j} failed"))
            } else {
                Ok(())
            }
        })
        .unwrap();
        let mut refused = false;
        for j in 0..100_000 {
            if !w.push(j) {
                refused = true;
                break;
            }
        }
        assert!(refused, "the stopped thread refuses jobs");
        match w.finish() {
            Err(Stopped::Failed(e)) => assert_eq!(e, "job 100 failed"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_panic_on_the_thread_is_an_error() {
        let mut w = Worker::spawn("test", (), |_: &mut (), j: u32| {
            assert!(j < 3, "job {j} is too big");
            Ok::<(), String>(())
        })
        .unwrap();
        for j in 0..10 {
            w.push(j);
        }
        match w.finish() {
            Err(Stopped::Panicked(m)) => assert!(m.contains("job 3 is too big"), "{m}"),
            other => panic!("{other:?}"),
        }
    }
}
