//! The process graph of cosim: everything that opens iceoryx2 nodes,
//! services or events. The transport ([`transport`]: step channels,
//! inboxes, outboxes and the waiter over the futex wake event of
//! [`futex_event`] and [`service`]), discovery of running graphs, the
//! live-command service, the distributed supervisor loop
//! ([`distributed`]), the node shells ([`nodes`]), scheduling and the
//! bench rings.

pub mod discovery;
pub mod distributed;
pub mod futex_event;
pub mod launch;
pub mod live;
pub mod nodes;
pub mod remote;
pub mod ring;
pub mod root;
pub mod sched;
pub mod service;
pub mod telemetry;
pub mod transport;
