//! Who holds control and whether motion is permitted: one operator at a time (the first page
//! to connect, or a viewer taking control once it is free); motion only while the operator's
//! page keeps sending heartbeats with its deadman held. Times are given by the caller, so the
//! rules are checked without waiting.

use std::time::{Duration, Instant};

/// What a connected page may do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Holds control: clicks, confirms, the deadman.
    Operator,
    /// Sees everything and may press Stop; may take control once it is free.
    Viewer,
}

/// Whether the robot may move now, and if not, why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Permit {
    /// The operator's deadman is held and its heartbeat is fresh.
    Granted,
    /// No page holds control: the operator's page was closed or its connection lost.
    NoOperator,
    /// The operator's page says the deadman is not held.
    DeadmanReleased,
    /// The operator's last heartbeat is older than the timeout (s since it came).
    HeartbeatLate(f64),
}

impl Permit {
    /// Whether motion may go on.
    pub fn is_granted(&self) -> bool {
        matches!(self, Permit::Granted)
    }
}

impl std::fmt::Display for Permit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Permit::Granted => f.write_str("the deadman is held"),
            Permit::NoOperator => f.write_str("the operator's page was closed or its connection lost"),
            Permit::DeadmanReleased => f.write_str("the deadman was released"),
            Permit::HeartbeatLate(age) => write!(f, "no heartbeat from the operator's page for {age:.2} s"),
        }
    }
}

/// The control of the robot among the connected pages (each a connection number).
#[derive(Debug, Clone)]
pub struct Control {
    holder: Option<u64>,
    held: bool,
    last_heartbeat: Option<Instant>,
    timeout: Duration,
}

impl Control {
    /// Nobody in control; a heartbeat older than `timeout` withdraws the permit.
    pub fn new(timeout: Duration) -> Self {
        Control { holder: None, held: false, last_heartbeat: None, timeout }
    }

    /// A page connects: it holds control when nobody does, else it views.
    pub fn join(&mut self, connection: u64) -> Role {
        self.take(connection)
    }

    /// A page asks for control: granted when nobody holds it (its deadman starts released).
    pub fn take(&mut self, connection: u64) -> Role {
        if self.holder.is_none() {
            self.holder = Some(connection);
            self.held = false;
            self.last_heartbeat = None;
        }
        self.role(connection)
    }

    /// A page disconnects: if it held control, control is free and the deadman released.
    pub fn leave(&mut self, connection: u64) {
        if self.holder == Some(connection) {
            self.holder = None;
            self.held = false;
            self.last_heartbeat = None;
        }
    }

    /// What `connection` may do.
    pub fn role(&self, connection: u64) -> Role {
        if self.holder == Some(connection) {
            Role::Operator
        } else {
            Role::Viewer
        }
    }

    /// Whether no page holds control.
    pub fn is_free(&self) -> bool {
        self.holder.is_none()
    }

    /// Whether the operator's page last said its deadman is held (regardless of its age).
    pub fn deadman_reported(&self) -> bool {
        self.holder.is_some() && self.held
    }

    /// A heartbeat from `connection` at `now`, saying whether its deadman is held. Ignored (and
    /// `false` returned) unless that page holds control.
    pub fn heartbeat(&mut self, connection: u64, held: bool, now: Instant) -> bool {
        if self.holder != Some(connection) {
            return false;
        }
        self.held = held;
        self.last_heartbeat = Some(now);
        true
    }

    /// Whether motion may go on at `now`.
    ///
    /// ```
    /// use std::time::{Duration, Instant};
    /// use rung_web::{Control, Permit, Role};
    /// let mut control = Control::new(Duration::from_millis(500));
    /// let t = Instant::now();
    /// assert_eq!(control.join(1), Role::Operator);
    /// assert_eq!(control.join(2), Role::Viewer);
    /// assert_eq!(control.permit(t), Permit::DeadmanReleased);
    /// assert!(!control.heartbeat(2, true, t), "a viewer's deadman counts for nothing");
    /// control.heartbeat(1, true, t);
    /// assert_eq!(control.permit(t + Duration::from_millis(400)), Permit::Granted);
    /// assert_eq!(control.permit(t + Duration::from_millis(600)), Permit::HeartbeatLate(0.6));
    /// control.leave(1);
    /// assert_eq!(control.permit(t), Permit::NoOperator);
    /// assert_eq!(control.take(2), Role::Operator);
    /// ```
    pub fn permit(&self, now: Instant) -> Permit {
        if self.holder.is_none() {
            return Permit::NoOperator;
        }
        let Some(at) = self.last_heartbeat else { return Permit::DeadmanReleased };
        if !self.held {
            return Permit::DeadmanReleased;
        }
        let age = now.saturating_duration_since(at);
        if age > self.timeout {
            return Permit::HeartbeatLate(age.as_secs_f64());
        }
        Permit::Granted
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn released_deadman_and_a_new_operator_start_without_a_permit() {
        let mut control = Control::new(Duration::from_millis(300));
        let t = Instant::now();
        control.join(7);
        control.heartbeat(7, true, t);
        assert!(control.permit(t).is_granted());
        control.heartbeat(7, false, t + Duration::from_millis(100));
        assert_eq!(control.permit(t + Duration::from_millis(100)), Permit::DeadmanReleased);
        // The operator leaves with the deadman held: the next one starts released.
        control.heartbeat(7, true, t + Duration::from_millis(150));
        control.leave(7);
        assert!(control.is_free());
        assert_eq!(control.join(8), Role::Operator);
        assert_eq!(control.permit(t + Duration::from_millis(160)), Permit::DeadmanReleased);
        // A page that never held control leaving changes nothing.
        control.join(9);
        control.leave(9);
        assert_eq!(control.role(8), Role::Operator);
    }
}
