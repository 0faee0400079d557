//! The live view: the Foxglove SDK's WebSocket server on 127.0.0.1, a second sink of a
//! writer's context, so it streams exactly the trace's topics as they are written.
//!
//! Foxglove's WebSocket protocol delivers a message only to the clients subscribed when
//! it is logged, so the messages a trace writes once (`/scene`, `/robot_description`)
//! are kept ([`Latched`]) and sent again to each client when it subscribes to their
//! channel.

use crate::sink::Latched;
use crate::{TraceError, LIVE_HOST};
use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{Context, PartialMetadata, WebSocketServer, WebSocketServerHandle};
use std::sync::Arc;

/// How long closing the live view waits for its connections to close.
const STOP_WAIT: std::time::Duration = std::time::Duration::from_secs(2);

pub(crate) struct Server {
    handle: WebSocketServerHandle,
}

/// Sends the latched messages of a channel to a client that subscribes to it.
struct Resend(Arc<Latched>);

impl ServerListener for Resend {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        let latched = self.0.lock().unwrap_or_else(|e| e.into_inner());
        for (raw, bytes, log_time) in latched.iter() {
            if raw.id() == channel.id() {
                raw.log_with_meta_to_sink(
                    bytes,
                    PartialMetadata::with_log_time(*log_time),
                    client.sink_id(),
                );
            }
        }
    }
}

impl Server {
    pub(crate) fn start(
        context: &Arc<Context>,
        port: u16,
        latched: Arc<Latched>,
    ) -> Result<Self, TraceError> {
        let handle = WebSocketServer::new()
            .name(format!("plume {}", crate::PLUME_VERSION))
            .bind(LIVE_HOST, port)
            .context(context)
            .listener(Arc::new(Resend(latched)))
            .start_blocking()
            .map_err(|source| TraceError::Foxglove {
                path: format!("live view on {LIVE_HOST}:{port}"),
                source,
            })?;
        Ok(Server { handle })
    }

    pub(crate) fn port(&self) -> u16 {
        self.handle.port()
    }

    /// Close every connection and stop listening, waiting until it has for at most
    /// [`STOP_WAIT`]: a viewer that stopped reading must not hold the run's end.
    pub(crate) fn stop(self) {
        let shutdown = self.handle.stop();
        let (done, wait) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            shutdown.wait_blocking();
            let _ = done.send(());
        });
        let _ = wait.recv_timeout(STOP_WAIT);
    }
}
