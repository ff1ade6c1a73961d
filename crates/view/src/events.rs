//! What the timeline marks: the start (and end) of each e-stop, RCM loss, watchdog hold and
//! insertion limiting, and the first commanded limit crossing.

use crate::period::{flag, ViewPeriod};

/// Events a page carries at most; later ones are counted, not kept.
pub const MAX_EVENTS: usize = 500;

/// The flags that make events, with the name the page shows.
pub const KINDS: [(u8, &str); 5] = [
    (flag::ESTOP, "e-stop"),
    (flag::RCM_LOST, "RCM lost"),
    (flag::WATCHDOG, "watchdog hold"),
    (flag::INSERTION_LIMITED, "insertion limited"),
    (flag::CROSSED, "limit crossed"),
];

/// One marked episode: from the first period its flag was set to the last (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    pub kind: &'static str,
    pub start_s: f64,
    pub end_s: f64,
}

/// Episodes as the periods come, in fixed memory.
#[derive(Clone, Debug)]
pub struct Events {
    pub events: Vec<Event>,
    /// Episodes past [`MAX_EVENTS`].
    pub dropped: usize,
    previous: u8,
    /// Where each kind's open episode is in `events`.
    open: [Option<usize>; KINDS.len()],
    crossed_once: bool,
}

impl Default for Events {
    fn default() -> Events {
        Events {
            events: Vec::with_capacity(MAX_EVENTS),
            dropped: 0,
            previous: 0,
            open: [None; KINDS.len()],
            crossed_once: false,
        }
    }
}

impl Events {
    pub fn push(&mut self, p: &ViewPeriod) {
        for (i, (bit, kind)) in KINDS.iter().enumerate() {
            let (now, before) = (p.flags & bit != 0, self.previous & bit != 0);
            if now && !before {
                // Only the first crossing is marked: the summary counts them all.
                if *bit == flag::CROSSED && std::mem::replace(&mut self.crossed_once, true) {
                    continue;
                }
                self.open[i] = self.start(kind, p.t_s);
            }
            match (now, self.open[i]) {
                (true, Some(e)) => self.events[e].end_s = p.t_s,
                (false, Some(_)) => self.open[i] = None,
                _ => {}
            }
        }
        self.previous = p.flags;
    }

    fn start(&mut self, kind: &'static str, t_s: f64) -> Option<usize> {
        if self.events.len() == MAX_EVENTS {
            self.dropped += 1;
            return None;
        }
        self.events.push(Event {
            kind,
            start_s: t_s,
            end_s: t_s,
        });
        Some(self.events.len() - 1)
    }
}
