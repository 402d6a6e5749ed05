//! The iceoryx2 service types of cosim: iceoryx2's `ipc::Service` with the
//! event's wake-up replaced. Every other part (shared memory, connections,
//! monitoring, node registry) is `ipc::Service`'s own.

use std::fmt::Debug;

use iceoryx2::unique_id_generator::unique_system_id::UniqueSystemId;
use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use iceoryx2_bb_lock_free::mpmc::counting_bit_set::RelocatableCountingBitSet;
use iceoryx2_cal::shm_allocator::bump_allocator::BumpAllocator;
use iceoryx2_cal::shm_allocator::pool_allocator::PoolAllocator;
use iceoryx2_cal::*;

use crate::futex_event::{FutexNotifier, FutexWaiter, FutexWord};

/// An event whose wake-up is a futex word in the event's shared memory.
pub type FutexEvent = event::common::EventImpl<
    RelocatableCountingBitSet,
    FutexWord,
    dynamic_storage::posix_shared_memory::Storage<event::trigger::State<RelocatableCountingBitSet, FutexWord>>,
    FutexNotifier,
    FutexWaiter,
>;

/// Declares an `ipc::Service` twin with another event implementation.
macro_rules! ipc_with_event {
    ($(#[$doc:meta])* $name:ident, $event:ty) => {
        $(#[$doc])*
        #[derive(Debug, Clone)]
        pub struct $name {}

        impl iceoryx2::service::Service for $name {
            type StaticStorage = static_storage::recommended::Ipc;
            type ConfigSerializer = serialize::recommended::Recommended;
            type PersistentDynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
                dynamic_storage::recommended::PersistentIpc<T>;
            type Bag = bag::recommended::Recommended;
            type DynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> = dynamic_storage::recommended::Ipc<T>;
            type ServiceNameHasher = hash::recommended::Recommended;
            type SharedMemory = shared_memory::recommended::Ipc<PoolAllocator>;
            type ResizableSharedMemory = resizable_shared_memory::recommended::Ipc<PoolAllocator>;
            type Connection = zero_copy_connection::recommended::Ipc;
            type Event = $event;
            type Monitoring = monitoring::recommended::Ipc;
            type Reactor = reactor::recommended::Ipc;
            type ArcThreadSafetyPolicy<T: Send + Debug + Abandonable> = arc_sync_policy::single_threaded::SingleThreaded<T>;
            type BlackboardMgmt<KeyType: Send + Sync + Debug + ZeroCopySend + 'static> = dynamic_storage::recommended::Ipc<KeyType>;
            type BlackboardPayload = shared_memory::recommended::Ipc<BumpAllocator>;
            type UniqueId = UniqueSystemId;
        }

        impl iceoryx2::service::internal::ServiceInternal<$name> for $name {}
    };
}

ipc_with_event!(
    /// `ipc::Service` with a futex wake-up ([`crate::futex_event`]): the
    /// service type of every cosim graph.
    FutexIpc,
    FutexEvent
);

ipc_with_event!(
    /// `ipc::Service` with iceoryx2's own shared-memory semaphore wake-up
    /// (measured by `cosim bench`; its `timed_wait` polls with sleeps).
    SemaphoreIpc,
    event::SemaphoreShmCountingBitSet
);
