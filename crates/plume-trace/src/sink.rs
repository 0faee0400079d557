//! The MCAP file itself, shared by the trace writers: records go in, errors come out
//! with the file's path, and closing is idempotent so that `Drop` can always finish
//! the file.

use crate::{TraceError, PLUME_VERSION};
use mcap::records::{MessageHeader, Metadata};
use mcap::{WriteOptions, Writer};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A channel added to a [`Sink`]: an index into its channel list, in the order added.
/// Valid for the sink that returned it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ChannelIndex(pub(crate) usize);

#[derive(Clone, Copy, Debug, Default)]
struct Channel {
    id: u16,
    sequence: u32,
}

pub(crate) struct Sink {
    pub(crate) path: PathBuf,
    /// `None` once closed.
    mcap: Option<Writer<BufWriter<File>>>,
    channels: Vec<Channel>,
    /// Messages written so far, on every channel.
    pub(crate) messages: u64,
    /// Reused for every message's JSON.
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

impl Sink {
    pub(crate) fn create(path: &Path) -> Result<Self, TraceError> {
        let path = path.to_path_buf();
        let file = File::create(&path).map_err(|source| TraceError::Io {
            path: path.clone(),
            source,
        })?;
        // zstd level 1: on these JSON traces it compresses as well as the default level
        // (64-link chain, 4800 frames: 15.7 MB against 17.2 MB) in half the run time.
        let options = WriteOptions::new()
            .compression_level(1)
            .library(format!("plume {PLUME_VERSION}"));
        let mcap = options
            .create(BufWriter::new(file))
            .map_err(|source| TraceError::Mcap {
                path: path.clone(),
                source,
            })?;
        Ok(Sink {
            path,
            mcap: Some(mcap),
            channels: Vec::new(),
            messages: 0,
            buffer: Vec::new(),
        })
    }

    fn mcap(&mut self) -> Result<&mut Writer<BufWriter<File>>, TraceError> {
        let path = &self.path;
        self.mcap.as_mut().ok_or_else(|| TraceError::Io {
            path: path.clone(),
            source: std::io::Error::other("the trace is already finished"),
        })
    }

    fn fail(&self) -> impl Fn(mcap::McapError) -> TraceError + '_ {
        |source| TraceError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    /// Add a JSON channel on `topic` with a JSON Schema (the MCAP writer writes a
    /// schema only once however many channels use it).
    pub(crate) fn add_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &serde_json::Value,
    ) -> Result<ChannelIndex, TraceError> {
        let data = serde_json::to_vec(schema).expect("a JSON value serialises");
        let w = self.mcap()?;
        let added = w
            .add_schema(schema_name, "jsonschema", &data)
            .and_then(|schema_id| w.add_channel(schema_id, topic, "json", &BTreeMap::new()));
        let id = added.map_err(self.fail())?;
        self.channels.push(Channel { id, sequence: 0 });
        Ok(ChannelIndex(self.channels.len() - 1))
    }

    pub(crate) fn write(
        &mut self,
        channel: ChannelIndex,
        log_time: u64,
        message: &impl Serialize,
    ) -> Result<(), TraceError> {
        let mut data = std::mem::take(&mut self.buffer);
        data.clear();
        serde_json::to_writer(&mut data, message).expect("plume's messages serialise");
        let c = self.channels[channel.0];
        let header = MessageHeader {
            channel_id: c.id,
            sequence: c.sequence,
            log_time,
            publish_time: log_time,
        };
        let written = self.mcap()?.write_to_known_channel(&header, &data);
        self.buffer = data;
        written.map_err(self.fail())?;
        self.channels[channel.0].sequence = c.sequence.wrapping_add(1);
        self.messages += 1;
        Ok(())
    }

    pub(crate) fn write_metadata(
        &mut self,
        name: &str,
        metadata: BTreeMap<String, String>,
    ) -> Result<(), TraceError> {
        let record = Metadata {
            name: name.to_owned(),
            metadata,
        };
        let written = self.mcap()?.write_metadata(&record);
        written.map_err(self.fail())
    }

    /// Write the summary section and footer, flush, and close. Idempotent.
    pub(crate) fn close(&mut self) -> Result<(), TraceError> {
        let Some(mut w) = self.mcap.take() else {
            return Ok(());
        };
        w.finish().map_err(self.fail())?;
        let mut file = w.into_inner();
        file.flush().map_err(|source| TraceError::Io {
            path: self.path.clone(),
            source,
        })
    }
}
