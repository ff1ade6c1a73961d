//! The live view's HTTP side: `GET /` is the page, `GET /ws` a WebSocket of frames; any
//! other request is refused. Each viewer's socket is written by a thread of its own.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use tungstenite::Message;

use super::feed::{Viewer, Viewers};

/// Longest request head read (bytes).
const MAX_HEAD: usize = 8192;

/// Accepts connections until `stop`; polls every 50 ms so that it can stop.
pub fn start(
    listener: TcpListener,
    page: Arc<str>,
    viewers: Arc<Viewers>,
    stop: Arc<AtomicBool>,
) -> std::io::Result<JoinHandle<()>> {
    listener.set_nonblocking(true)?;
    Ok(std::thread::spawn(move || {
        while !stop.load(Ordering::Relaxed) {
            match listener.accept() {
                Ok((stream, _)) => {
                    let (page, viewers, stop) = (page.clone(), viewers.clone(), stop.clone());
                    std::thread::spawn(move || serve(stream, &page, &viewers, &stop));
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    std::thread::sleep(Duration::from_millis(50));
                }
                Err(_) => std::thread::sleep(Duration::from_millis(50)),
            }
        }
    }))
}

fn serve(stream: TcpStream, page: &str, viewers: &Viewers, stop: &AtomicBool) {
    let _ = stream.set_nonblocking(false);
    let _ = stream.set_read_timeout(Some(Duration::from_secs(5)));
    let _ = stream.set_nodelay(true);
    let Some(path) = request_path(&stream) else {
        return;
    };
    match path.as_str() {
        "/" | "/index.html" => respond(stream, "200 OK", "text/html; charset=utf-8", page),
        "/ws" => feed(stream, viewers, stop),
        _ => respond(stream, "404 Not Found", "text/plain", "not found\n"),
    }
}

/// The path of the request line, read without consuming it (the WebSocket handshake
/// reads the request itself).
fn request_path(stream: &TcpStream) -> Option<String> {
    let mut head = [0u8; MAX_HEAD];
    for _ in 0..100 {
        let n = stream.peek(&mut head).ok()?;
        if n == 0 {
            return None;
        }
        let text = String::from_utf8_lossy(&head[..n]);
        if let Some(line) = text.split("\r\n").next().filter(|_| text.contains("\r\n")) {
            let mut words = line.split(' ');
            return match (words.next(), words.next()) {
                (Some("GET"), Some(path)) => Some(path.split('?').next()?.to_string()),
                _ => None,
            };
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    None
}

fn respond(mut stream: TcpStream, status: &str, kind: &str, body: &str) {
    // The request is read so that closing the socket does not reset the connection.
    let mut head = [0u8; MAX_HEAD];
    let _ = stream.read(&mut head);
    let _ = write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\n\
         Cache-Control: no-store\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    let _ = stream.flush();
}

/// A viewer: its queue registered, then every message written as it comes.
fn feed(stream: TcpStream, viewers: &Viewers, stop: &AtomicBool) {
    let Ok(mut socket) = tungstenite::accept(stream) else {
        return;
    };
    let _ = socket
        .get_ref()
        .set_write_timeout(Some(Duration::from_secs(2)));
    let viewer = Arc::new(Viewer::new());
    viewers
        .0
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(viewer.clone());
    while !stop.load(Ordering::Relaxed) {
        let Some(message) = viewer.next(Duration::from_millis(200)) else {
            continue;
        };
        if socket.send(Message::text(message.as_ref())).is_err() {
            break;
        }
    }
    viewer.open.store(false, Ordering::Relaxed);
    let _ = socket.close(None);
}
