//! The bridge's port under `launch --isolated`: the nodes and the bridge
//! live in a private network namespace, whose loopback the host's Foxglove
//! cannot reach. A Unix socket (a file, shared by both sides, unlike
//! loopback) carries each connection across: the launcher outside accepts on
//! the host's `ADDR:PORT` and connects to the socket; the bridge inside
//! accepts on the socket and connects to its own server. Only bytes are
//! copied; the socket file is the user's alone (mode 0600).

use anyhow::{Context as _, Result};
use std::net::SocketAddr;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use tokio::net::{TcpListener, TcpStream, UnixListener, UnixStream};

/// Set in the environment of an isolated launch: the socket to serve.
pub const SOCKET_ENV: &str = "WL_FOXGLOVE_SOCKET";

/// The socket of the launcher with process id `pid`.
pub fn socket_path(pid: u32) -> PathBuf {
    std::env::temp_dir().join(format!("wheel-loader-foxglove-{pid}.sock"))
}

/// Copies both ways until either side closes.
async fn pipe<A, B>(mut a: A, mut b: B)
where
    A: tokio::io::AsyncRead + tokio::io::AsyncWrite + Unpin,
    B: tokio::io::AsyncRead + tokio::io::AsyncWrite + Unpin,
{
    let _ = tokio::io::copy_bidirectional(&mut a, &mut b).await;
}

/// Outside: accepts on `listen` and carries each connection to `socket`.
/// Binds before it returns (so a port in use stops the launch at once).
pub async fn host_side(
    listen: SocketAddr,
    socket: PathBuf,
) -> Result<impl std::future::Future<Output = ()>> {
    let tcp = TcpListener::bind(listen)
        .await
        .with_context(|| format!("cannot serve the Foxglove WebSocket on {listen}"))?;
    Ok(async move {
        while let Ok((client, _)) = tcp.accept().await {
            let socket = socket.clone();
            tokio::spawn(async move {
                // Not there yet (the bridge still starting): the viewer retries.
                if let Ok(inner) = UnixStream::connect(&socket).await {
                    pipe(client, inner).await;
                }
            });
        }
    })
}

/// Inside: accepts on `socket` and carries each connection to `server`.
pub fn namespace_side(
    socket: &Path,
    server: SocketAddr,
) -> Result<impl std::future::Future<Output = ()>> {
    let _ = std::fs::remove_file(socket);
    let unix = UnixListener::bind(socket)
        .with_context(|| format!("cannot listen on {}", socket.display()))?;
    std::fs::set_permissions(socket, std::fs::Permissions::from_mode(0o600))
        .with_context(|| format!("cannot restrict {}", socket.display()))?;
    Ok(async move {
        while let Ok((outer, _)) = unix.accept().await {
            tokio::spawn(async move {
                if let Ok(inner) = TcpStream::connect(server).await {
                    pipe(outer, inner).await;
                }
            });
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::io::{AsyncReadExt, AsyncWriteExt};

    #[test]
    fn bytes_cross_from_the_host_port_through_the_socket_to_the_server() {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .expect("runtime");
        rt.block_on(async {
            // An echo server in the role of the bridge's WebSocket server.
            let server = TcpListener::bind("127.0.0.1:0").await.expect("bind");
            let server_addr = server.local_addr().expect("addr");
            tokio::spawn(async move {
                while let Ok((mut c, _)) = server.accept().await {
                    tokio::spawn(async move {
                        let mut buf = [0u8; 64];
                        while let Ok(n) = c.read(&mut buf).await {
                            if n == 0 || c.write_all(&buf[..n]).await.is_err() {
                                break;
                            }
                        }
                    });
                }
            });
            let socket =
                std::env::temp_dir().join(format!("wl-forward-test-{}.sock", std::process::id()));
            tokio::spawn(namespace_side(&socket, server_addr).expect("socket side"));
            let probe = TcpListener::bind("127.0.0.1:0").await.expect("free port");
            let host_addr = probe.local_addr().expect("addr");
            drop(probe);
            tokio::spawn(
                host_side(host_addr, socket.clone())
                    .await
                    .expect("host side"),
            );
            let mut c = TcpStream::connect(host_addr).await.expect("connect");
            c.write_all(b"hello through the namespace")
                .await
                .expect("write");
            let mut got = vec![0u8; 27];
            c.read_exact(&mut got).await.expect("read");
            assert_eq!(&got, b"hello through the namespace");
            let mode = std::fs::metadata(&socket)
                .expect("socket")
                .permissions()
                .mode();
            assert_eq!(mode & 0o777, 0o600);
            let _ = std::fs::remove_file(&socket);
        });
    }
}
