//! The accept loop: HTTP/1 and HTTP/2 connections served by hyper with the limits that keep the
//! server reachable under idle or slow clients (issue 17 point 2): a header read timeout (also
//! the idle timeout of a kept-alive connection between requests), a body read timeout (a layer
//! in `app`), a cap on open connections (beyond it a 503 problem, then close), and a raised
//! soft descriptor limit.

use axum::Router;
use hyper_util::rt::{TokioExecutor, TokioIo, TokioTimer};
use hyper_util::server::conn::auto::Builder;
use hyper_util::server::graceful::GracefulShutdown;
use hyper_util::service::TowerToHyperService;
use std::sync::Arc;
use std::time::Duration;
use tokio::io::AsyncWriteExt;
use tokio::net::TcpListener;
use tokio::sync::Semaphore;

/// Connection limits of the accept loop.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Time to receive a request's headers, and the longest idle gap between requests.
    pub header_timeout: Duration,
    /// Connections held at once.
    pub max_connections: usize,
}

/// The answer to a connection beyond the cap (then closed).
fn too_many() -> Vec<u8> {
    let body = crate::error::ApiError::new(
        axum::http::StatusCode::SERVICE_UNAVAILABLE,
        crate::error::ErrorCode::TooManyConnections,
        "the server holds its maximum number of connections; retry later",
    )
    .problem();
    let body = serde_json::to_string(&body).unwrap_or_default();
    format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: application/problem+json\r\nretry-after: 1\r\nconnection: close\r\ncontent-length: {}\r\n\r\n{body}",
        body.len()
    )
    .into_bytes()
}

/// Raise the soft RLIMIT_NOFILE to the hard limit (at most 1 Mi). Returns (before, after);
/// None where it cannot be read.
pub fn raise_fd_limit() -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        let mut r = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: getrlimit/setrlimit only read and write the struct passed by pointer.
        if unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut r) } != 0 {
            return None;
        }
        let before: u64 = r.rlim_cur;
        let want: u64 = r.rlim_max.min(1 << 20);
        if want > before {
            r.rlim_cur = want;
            // SAFETY: as above.
            if unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &r) } == 0 {
                return Some((before, want));
            }
        }
        Some((before, before))
    }
    #[cfg(not(unix))]
    None
}

/// Serve `router` on `listener` until `shutdown` completes, then let open requests finish.
///
/// # Errors
/// Never for per-connection failures (they are logged); the signature matches `axum::serve`.
pub async fn serve(
    listener: TcpListener,
    router: Router,
    limits: Limits,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let mut builder = Builder::new(TokioExecutor::new());
    builder
        .http1()
        .timer(TokioTimer::new())
        .header_read_timeout(limits.header_timeout);
    builder
        .http2()
        .timer(TokioTimer::new())
        .keep_alive_interval(Some(limits.header_timeout))
        .keep_alive_timeout(limits.header_timeout);
    let builder = Arc::new(builder);
    let slots = Arc::new(Semaphore::new(limits.max_connections.max(1)));
    let graceful = GracefulShutdown::new();
    let refusal: Arc<[u8]> = too_many().into();
    tokio::pin!(shutdown);
    loop {
        let (mut stream, peer) = tokio::select! {
            () = &mut shutdown => break,
            accepted = listener.accept() => match accepted {
                Ok(a) => a,
                Err(e) => {
                    // EMFILE and friends: back off instead of spinning
                    tracing::warn!(error = %e, "accept failed");
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
        };
        let Ok(permit) = slots.clone().try_acquire_owned() else {
            let refusal = refusal.clone();
            tokio::spawn(async move {
                let _ =
                    tokio::time::timeout(Duration::from_secs(1), stream.write_all(&refusal)).await;
                let _ = stream.shutdown().await;
            });
            continue;
        };
        let _ = stream.set_nodelay(true);
        let svc = TowerToHyperService::new(router.clone());
        let conn = builder
            .serve_connection_with_upgrades(TokioIo::new(stream), svc)
            .into_owned();
        let conn = graceful.watch(conn);
        tokio::spawn(async move {
            if let Err(e) = conn.await {
                tracing::debug!(%peer, error = %e, "connection ended with an error");
            }
            drop(permit);
        });
    }
    drop(listener);
    // requests in flight get a bounded time to finish
    let _ = tokio::time::timeout(Duration::from_secs(10), graceful.shutdown()).await;
    Ok(())
}
