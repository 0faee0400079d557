//! Where a trace's messages go, shared by the trace writers: one Foxglove SDK
//! [`Context`] per writer, whose sinks are the MCAP file and, with the `live` feature,
//! a WebSocket server. Each message is encoded once and reaches every sink; closing is
//! idempotent so that `Drop` can always finish the file.
//!
//! The SDK's channels return nothing when a sink fails to take a message, so the file
//! is written through a [`Watched`] writer that keeps the first I/O error: the next
//! frame, metadata record or finish returns it.

use crate::TraceError;
use foxglove::{Context, Encode, McapWriteOptions, McapWriterHandle, PartialMetadata, RawChannel};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// A channel added to a [`Sink`]: an index into its channel list, in the order added.
/// Valid for the sink that returned it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ChannelIndex(pub(crate) usize);

/// The messages written once that a live viewer connecting later must still get
/// (`/scene`, `/robot_description`): per channel, the encoded message and its log time.
pub(crate) type Latched = Mutex<Vec<(Arc<RawChannel>, Vec<u8>, u64)>>;

/// What a trace is written to: the file (or, in tests, a stand-in).
pub(crate) trait Output: Write + Seek + Send {}
impl<T: Write + Seek + Send> Output for T {}

/// The trace file, keeping the first error the SDK's writer met on it.
pub(crate) struct Watched {
    file: Box<dyn Output>,
    failed: Arc<Mutex<Option<std::io::Error>>>,
}

impl Watched {
    fn keep<T>(&self, r: std::io::Result<T>) -> std::io::Result<T> {
        if let Err(e) = &r {
            let mut failed = self.failed.lock().unwrap_or_else(|e| e.into_inner());
            if failed.is_none() {
                *failed = Some(copy(e));
            }
        }
        r
    }
}

/// An I/O error again (`io::Error` is not `Clone`), its OS code kept where it has one.
fn copy(e: &std::io::Error) -> std::io::Error {
    match e.raw_os_error() {
        Some(code) => std::io::Error::from_raw_os_error(code),
        None => std::io::Error::new(e.kind(), e.to_string()),
    }
}

impl Write for Watched {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let r = self.file.write(buf);
        self.keep(r)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        let r = self.file.flush();
        self.keep(r)
    }
}

impl Seek for Watched {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        let r = self.file.seek(pos);
        self.keep(r)
    }
}

pub(crate) struct Sink {
    /// The trace file (`None`: live view only).
    pub(crate) path: Option<PathBuf>,
    context: Arc<Context>,
    /// `None` once closed, or without a file.
    file: Option<McapWriterHandle<Watched>>,
    /// The first I/O error on the file.
    failed: Arc<Mutex<Option<std::io::Error>>>,
    /// Whether [`close`](Self::close) ran.
    closed: bool,
    #[cfg(feature = "live")]
    live: Option<crate::live::Server>,
    channels: Vec<Arc<RawChannel>>,
    latched: Arc<Latched>,
    /// Messages written so far, on every channel.
    pub(crate) messages: u64,
    /// Reused for every message's bytes.
    buffer: Vec<u8>,
}

impl std::fmt::Debug for Sink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sink")
            .field("path", &self.path)
            .field("messages", &self.messages)
            .finish()
    }
}

/// Where a writer sends its messages: a file, a live view, or both.
#[derive(Clone, Debug, Default)]
pub struct Outputs {
    /// The MCAP file to create (or truncate).
    pub file: Option<PathBuf>,
    /// Serve the run live over the Foxglove WebSocket protocol on 127.0.0.1 at this
    /// port (0: any free port; see [`TraceWriter::live_port`](crate::TraceWriter::live_port)).
    /// Needs the `live` feature.
    pub live_port: Option<u16>,
}

impl Sink {
    pub(crate) fn open(outputs: &Outputs) -> Result<Self, TraceError> {
        let context = Context::new();
        let latched: Arc<Latched> = Arc::default();
        // The live view first: a port that is taken must not cost the user the file
        // that `--out` names.
        #[cfg(feature = "live")]
        let live = match outputs.live_port {
            None => None,
            Some(port) => Some(crate::live::Server::start(&context, port, latched.clone())?),
        };
        #[cfg(not(feature = "live"))]
        if outputs.live_port.is_some() {
            return Err(TraceError::NoLive);
        }
        let failed = Arc::default();
        let path = outputs.file.clone();
        let file = match &path {
            None => None,
            Some(path) => {
                let file = File::create(path).map_err(|source| TraceError::Io {
                    path: path.clone(),
                    source,
                })?;
                let watched = Watched {
                    file: Box::new(BufWriter::new(file)),
                    failed: Arc::clone(&failed),
                };
                // zstd level 1: on plume's first (JSON) traces it compressed as well as
                // the default level (64-link chain, 4800 frames: 15.7 MB against
                // 17.2 MB) in half the run time.
                let options = McapWriteOptions::new().compression_level(1);
                let handle = context
                    .mcap_writer_with_options(options)
                    .create(watched)
                    .map_err(|source| TraceError::Foxglove {
                        path: path.display().to_string(),
                        source,
                    })?;
                Some(handle)
            }
        };
        Ok(Sink {
            path,
            context,
            file,
            failed,
            closed: false,
            #[cfg(feature = "live")]
            live,
            channels: Vec::new(),
            latched,
            messages: 0,
            buffer: Vec::new(),
        })
    }

    /// The first error the file met, if any: every later call reports it again, since
    /// the file stays broken.
    pub(crate) fn check(&mut self) -> Result<(), TraceError> {
        if self.closed {
            return Err(TraceError::Io {
                path: self.path.clone().unwrap_or_default(),
                source: std::io::Error::other("the trace is already finished"),
            });
        }
        let failed = self.failed.lock().unwrap_or_else(|e| e.into_inner());
        match failed.as_ref() {
            None => Ok(()),
            Some(e) => Err(TraceError::Io {
                path: self.path.clone().unwrap_or_default(),
                source: copy(e),
            }),
        }
    }

    /// The port of the live view, if there is one.
    pub(crate) fn live_port(&self) -> Option<u16> {
        #[cfg(feature = "live")]
        return self.live.as_ref().map(|s| s.port());
        #[cfg(not(feature = "live"))]
        None
    }

    fn push(&mut self, channel: Arc<RawChannel>) -> ChannelIndex {
        self.channels.push(channel);
        ChannelIndex(self.channels.len() - 1)
    }

    /// Add a channel of one of the SDK's typed messages (protobuf, with its schema).
    pub(crate) fn add_typed<T: Encode>(&mut self, topic: &str) -> Result<ChannelIndex, TraceError> {
        let channel = self
            .context
            .channel_builder(topic)
            .message_encoding(T::get_message_encoding())
            .schema(T::get_schema())
            .build_raw()
            .map_err(|source| self.fail(source))?;
        Ok(self.push(channel))
    }

    /// Add a JSON channel on `topic` with a JSON Schema.
    pub(crate) fn add_json(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &serde_json::Value,
    ) -> Result<ChannelIndex, TraceError> {
        let data = serde_json::to_vec(schema).expect("a JSON value serialises");
        let channel = self
            .context
            .channel_builder(topic)
            .message_encoding("json")
            .schema(foxglove::Schema::new(schema_name, "jsonschema", data))
            .build_raw()
            .map_err(|source| self.fail(source))?;
        Ok(self.push(channel))
    }

    fn fail(&self, source: foxglove::FoxgloveError) -> TraceError {
        TraceError::Foxglove {
            path: self.describe(),
            source,
        }
    }

    /// The file's path, or `live view` without one: what an error names.
    fn describe(&self) -> String {
        self.path
            .as_ref()
            .map_or_else(|| "live view".to_owned(), |p| p.display().to_string())
    }

    fn send(&mut self, channel: ChannelIndex, log_time: u64, latch: bool) {
        let raw = &self.channels[channel.0];
        let meta = PartialMetadata::with_log_time(log_time);
        // A latched message is kept and logged under the lock the resend to a new
        // subscriber takes, so a viewer subscribing meanwhile gets it at least once
        // (twice if its subscription lands while the lock is held).
        let held = latch.then(|| {
            let mut latched = self.latched.lock().unwrap_or_else(|e| e.into_inner());
            latched.push((raw.clone(), self.buffer.clone(), log_time));
            latched
        });
        raw.log_with_meta(&self.buffer, meta);
        drop(held);
        self.messages += 1;
    }

    /// Write one of the SDK's messages; `latch`: also send it to every live viewer
    /// that subscribes later (a message written once).
    pub(crate) fn write_typed<T: Encode>(
        &mut self,
        channel: ChannelIndex,
        log_time: u64,
        message: &T,
        latch: bool,
    ) {
        self.buffer.clear();
        if message.encode(&mut self.buffer).is_err() {
            unreachable!("a Vec grows for every protobuf message");
        }
        self.send(channel, log_time, latch);
    }

    /// Write one JSON message (see [`write_typed`](Self::write_typed) for `latch`).
    pub(crate) fn write_json(
        &mut self,
        channel: ChannelIndex,
        log_time: u64,
        message: &impl Serialize,
        latch: bool,
    ) {
        self.buffer.clear();
        serde_json::to_writer(&mut self.buffer, message).expect("plume's messages serialise");
        self.send(channel, log_time, latch);
    }

    pub(crate) fn write_metadata(
        &mut self,
        name: &str,
        metadata: BTreeMap<String, String>,
    ) -> Result<(), TraceError> {
        self.check()?;
        let Some(file) = &self.file else {
            return Ok(());
        };
        file.write_metadata(name, metadata)
            .map_err(|source| self.fail(source))
    }

    /// Write the summary section and footer, flush, and close the file; then stop the
    /// live view. Idempotent.
    pub(crate) fn close(&mut self) -> Result<(), TraceError> {
        if self.closed {
            return Ok(());
        }
        let finished = match self.file.take() {
            None => Ok(()),
            Some(file) => match (self.check(), file.close()) {
                (Err(e), _) => Err(e),
                (Ok(()), Ok(_)) => self.check(),
                (Ok(()), Err(source)) => Err(self.fail(source)),
            },
        };
        self.closed = true;
        #[cfg(feature = "live")]
        if let Some(live) = self.live.take() {
            live.stop();
        }
        finished
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use foxglove::messages::FrameTransforms;
    use std::io::Cursor;

    /// Takes `room` bytes, then fails every write as a full disk does.
    struct Filling {
        inner: Cursor<Vec<u8>>,
        room: usize,
    }

    impl Write for Filling {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.inner.get_ref().len() + buf.len() > self.room {
                return Err(std::io::Error::from_raw_os_error(28)); // ENOSPC
            }
            self.inner.write(buf)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Seek for Filling {
        fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
            self.inner.seek(pos)
        }
    }

    #[test]
    fn a_failed_write_is_reported_by_the_next_check_and_by_close() {
        let context = Context::new();
        let failed = Arc::default();
        let watched = Watched {
            file: Box::new(Filling {
                inner: Cursor::new(Vec::new()),
                room: 4096,
            }),
            failed: Arc::clone(&failed),
        };
        // No compression and small chunks: the messages reach the writer at once.
        let options = McapWriteOptions::new()
            .compression(None)
            .chunk_size(Some(256));
        let file = context
            .mcap_writer_with_options(options)
            .create(watched)
            .unwrap();
        let mut sink = Sink {
            path: Some(PathBuf::from("full.mcap")),
            context,
            file: Some(file),
            failed,
            closed: false,
            #[cfg(feature = "live")]
            live: None,
            channels: Vec::new(),
            latched: Arc::default(),
            messages: 0,
            buffer: Vec::new(),
        };
        let tf = sink.add_typed::<FrameTransforms>("/tf").unwrap();
        let message = crate::messages::Transforms::new((0..20).map(|_| ("world", "link")));
        sink.check().unwrap();
        // 20 transforms are ~1.6 kB a message: the third cannot fit in 4096 bytes.
        for k in 0..10 {
            sink.write_typed(tf, k, &message.0, false);
        }
        let e = sink.check().unwrap_err();
        assert!(
            matches!(&e, TraceError::Io { source, .. } if source.raw_os_error() == Some(28)),
            "{e}"
        );
        assert!(
            sink.close().is_err(),
            "the file could not be finished either"
        );
        assert!(sink.check().is_err(), "finished");
    }
}
