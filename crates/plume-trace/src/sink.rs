//! Where a trace's messages go, shared by the trace writers: one Foxglove SDK
//! [`Context`] per writer, whose sinks are the MCAP file and, with the `live` feature,
//! a WebSocket server. Each message is encoded once and reaches every sink; closing is
//! idempotent so that `Drop` can always finish the file.
//!
//! The SDK's channels report nothing when a sink fails to take a message (it logs a
//! warning); a file that could not be written shows up as an error when the writer
//! finishes it.

use crate::TraceError;
use foxglove::{Context, Encode, McapWriteOptions, McapWriterHandle, PartialMetadata, RawChannel};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::sync::Arc;

/// A channel added to a [`Sink`]: an index into its channel list, in the order added.
/// Valid for the sink that returned it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ChannelIndex(pub(crate) usize);

/// The messages written once that a live viewer connecting later must still get
/// (`/scene`, `/robot_description`): per channel, the encoded message and its log time.
pub(crate) type Latched = std::sync::Mutex<Vec<(Arc<RawChannel>, Vec<u8>, u64)>>;

pub(crate) struct Sink {
    /// The trace file (`None`: live view only).
    pub(crate) path: Option<PathBuf>,
    context: Arc<Context>,
    /// `None` once closed, or without a file.
    file: Option<McapWriterHandle<BufWriter<File>>>,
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
        let path = outputs.file.clone();
        let file = match &path {
            None => None,
            Some(path) => {
                let file = File::create(path).map_err(|source| TraceError::Io {
                    path: path.clone(),
                    source,
                })?;
                // zstd level 1: on JSON traces it compressed as well as the default level
                // (64-link chain, 4800 frames: 15.7 MB against 17.2 MB) in half the run time.
                let options = McapWriteOptions::new().compression_level(1);
                let handle = context
                    .mcap_writer_with_options(options)
                    .create(BufWriter::new(file))
                    .map_err(|source| TraceError::Foxglove {
                        path: path.display().to_string(),
                        source,
                    })?;
                Some(handle)
            }
        };
        #[cfg(feature = "live")]
        let live = match outputs.live_port {
            None => None,
            Some(port) => Some(crate::live::Server::start(&context, port, latched.clone())?),
        };
        #[cfg(not(feature = "live"))]
        if outputs.live_port.is_some() {
            return Err(TraceError::NoLive);
        }
        Ok(Sink {
            path,
            context,
            file,
            #[cfg(feature = "live")]
            live,
            channels: Vec::new(),
            latched,
            messages: 0,
            buffer: Vec::new(),
        })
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
        raw.log_with_meta(&self.buffer, PartialMetadata::with_log_time(log_time));
        if latch {
            let mut latched = self.latched.lock().unwrap_or_else(|e| e.into_inner());
            latched.push((raw.clone(), self.buffer.clone(), log_time));
        }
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
        let Some(file) = &self.file else {
            return Ok(());
        };
        file.write_metadata(name, metadata)
            .map_err(|source| self.fail(source))
    }

    /// Write the summary section and footer, flush, and close the file; stop the live
    /// view. Idempotent.
    pub(crate) fn close(&mut self) -> Result<(), TraceError> {
        #[cfg(feature = "live")]
        if let Some(live) = self.live.take() {
            live.stop();
        }
        let Some(file) = self.file.take() else {
            return Ok(());
        };
        file.close().map(drop).map_err(|source| self.fail(source))
    }
}
