//! The live view's server: the page at `/`, frames at `/ws` at the display rate with the
//! loop's numbers, nothing else served, and viewers that leave or stall costing the loop
//! nothing but their own frames.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::time::Duration;

use pivot_twin::run::observe::PeriodSink;
use pivot_twin::{run, RunOptions, Scene};
use pivot_view::live::LiveView;

fn scene() -> Scene {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml");
    Scene::load(
        &file,
        &["duration_s=2".to_string(), "plant=\"ideal\"".to_string()],
    )
    .unwrap()
}

fn get(address: std::net::SocketAddr, path: &str) -> String {
    let mut s = TcpStream::connect(address).unwrap();
    write!(s, "GET {path} HTTP/1.1\r\nHost: x\r\n\r\n").unwrap();
    let mut text = String::new();
    s.read_to_string(&mut text).unwrap();
    text
}

#[test]
fn the_page_is_served_and_nothing_else() {
    let view = LiveView::serve("127.0.0.1:0".parse().unwrap(), &scene()).unwrap();
    let page = get(view.address(), "/");
    assert!(page.starts_with("HTTP/1.1 200 OK"), "{}", &page[..60]);
    assert!(page.contains("\"live\":{") && page.contains("id=\"pivot-data\""));
    let other = get(view.address(), "/../etc/passwd");
    assert!(other.starts_with("HTTP/1.1 404"), "{other}");
    view.finish();
}

/// A paced stand-in is not needed: the loop runs unpaced and the broadcaster keeps up
/// with what it can; every frame a viewer gets is one the loop recorded, in order.
#[test]
fn a_viewer_gets_the_loops_frames_in_order_and_may_leave() {
    let scene = scene();
    let mut view = LiveView::serve("127.0.0.1:0".parse().unwrap(), &scene).unwrap();
    let address = view.address();
    let reader = std::thread::spawn(move || {
        let (mut socket, _) = tungstenite::connect(format!("ws://{address}/ws")).unwrap();
        let mut times = Vec::new();
        while let Ok(m) = socket.read() {
            let v: serde_json::Value = serde_json::from_str(m.to_text().unwrap()).unwrap();
            times.push(v["t_s"].as_f64().unwrap());
            assert_eq!(v["q"].as_array().unwrap().len(), 9);
            if times.len() == 5 {
                break;
            }
        }
        times
    });
    let leaver = std::thread::spawn(move || {
        let (socket, _) = tungstenite::connect(format!("ws://{address}/ws")).unwrap();
        drop(socket);
    });
    leaver.join().unwrap();
    // Slow periods, so that the broadcaster sees many frames.
    struct Slow<'a>(&'a mut LiveView);
    impl PeriodSink for Slow<'_> {
        fn period(
            &mut self,
            trace: &pivot_twin::record::trace::Trace,
            cannula: Option<&nalgebra::Isometry3<f64>>,
        ) -> Result<(), String> {
            std::thread::sleep(Duration::from_micros(200));
            self.0.period(trace, cannula)
        }
        fn flush(&mut self) -> Result<(), String> {
            Ok(())
        }
    }
    std::thread::sleep(Duration::from_millis(300));
    run(
        &scene,
        RunOptions {
            sink: Some(&mut Slow(&mut view)),
            ..RunOptions::default()
        },
    )
    .unwrap();
    let times = reader.join().unwrap();
    assert_eq!(times.len(), 5);
    for w in times.windows(2) {
        assert!(w[1] > w[0], "{times:?}");
        // Frames are 1/30 s apart at least (the display rate), on period ends.
        assert!(w[1] - w[0] >= 1.0 / 30.0 - 1e-3, "{times:?}");
    }
    for t in &times {
        assert!(
            (t * 1000.0 - (t * 1000.0).round()).abs() < 1e-6,
            "{t} is not a period end"
        );
    }
    view.finish();
}
