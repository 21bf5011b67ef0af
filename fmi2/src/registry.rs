//! The registry of live instances: it turns a component pointer back into an instance without
//! reading through it, and it is the instance's lock.
//!
//! A handle (the fmi2Component a host gets) is `HANDLE_BASE | id << SLOT_BITS | slot`: `slot`
//! indexes a static table, `id` is counted up once per fmi2Instantiate, so no handle is issued
//! twice and none equals a user-space pointer. Each slot's one atomic word holds the id of the
//! instance in it, whether it was freed, whether a call owns it (`BUSY`) and how many refused
//! calls are still logging through its host (`GUESTS`). A call is one compare-exchange on that
//! word (it checks that the id is live and takes the instance's lock at once) and one
//! fetch-sub when it returns; whoever leaves a freed word with no owner and no guest frees the
//! instance, so fmi2FreeInstance during a call (another thread's, or from inside the logger)
//! unregisters at once and the memory goes when the last call on it returns.

use crate::host::Host;
use crate::instance::InstanceState;
use crate::mode::Mode;
use crate::{sys, Model};
use std::any::TypeId;
use std::cell::UnsafeCell;
use std::ptr;
use std::sync::atomic::{AtomicPtr, AtomicU64, Ordering::*};

/// One instance as the registry holds it: the host's side is shared with refused calls (to log
/// the refusal), the state only with the call that owns the slot's word.
pub(crate) struct Instance<M> {
    pub host: Host,
    state: UnsafeCell<InstanceState<M>>,
}

#[cfg(target_pointer_width = "64")]
mod layout {
    /// Above every user-space address (x86-64, AArch64 even with a pointer tag).
    pub const HANDLE_BASE: usize = 0xF5F0_0000_0000_0000;
    pub const SLOT_BITS: u32 = 12;
    pub const ID_BITS: u32 = 40;
}
#[cfg(not(target_pointer_width = "64"))]
mod layout {
    pub const HANDLE_BASE: usize = 0xF000_0000;
    pub const SLOT_BITS: u32 = 8;
    pub const ID_BITS: u32 = 20;
}
use layout::{HANDLE_BASE, ID_BITS, SLOT_BITS};
/// The bits of a handle below `HANDLE_BASE`: id and slot.
const LOW: usize = (1 << (SLOT_BITS + ID_BITS)) - 1;

/// How many instances of one FMU binary may be alive at once.
pub(crate) const CAPACITY: usize = 1 << SLOT_BITS;
const MAX_ID: u64 = (1 << ID_BITS) - 1;

// The slot word: id << ID_SHIFT | FREED | BUSY | guests. 0 is a vacant slot, FREED alone one
// being filled (id 0 is never issued, so no handle matches either).
const ID_SHIFT: u32 = 24;
const FREED: u64 = 1 << 23;
const BUSY: u64 = 1 << 22;
const GUESTS: u64 = BUSY - 1;

/// 32 bytes, four to a pair of cache lines; [`probe`] spreads instances over the pairs first,
/// so that the threads of a sweep do not share the line of their words.
#[repr(align(32))]
struct Slot {
    word: AtomicU64,
    /// `Box<Instance<M>>::into_raw`; valid while the word holds a live id.
    inst: AtomicPtr<()>,
    /// `TypeId::of::<Instance<M>>` as a function pointer: which model `inst` is.
    kind: AtomicPtr<()>,
}

/// The one process-wide mutable value of the layer (no model state is in it; static memory, so
/// nothing of it stays allocated when the host unloads the FMU).
static SLOTS: [Slot; CAPACITY] = [const {
    Slot {
        word: AtomicU64::new(0),
        inst: AtomicPtr::new(ptr::null_mut()),
        kind: AtomicPtr::new(ptr::null_mut()),
    }
}; CAPACITY];
static NEXT_ID: AtomicU64 = AtomicU64::new(1);

const PER_PAIR: usize = 4;

/// The slot tried k-th by [`Instance::register`]: one per 128 bytes before any pair holds two.
fn probe(k: usize) -> usize {
    (k % (CAPACITY / PER_PAIR)) * PER_PAIR + k / (CAPACITY / PER_PAIR)
}

fn kind_of<M: Model>() -> *mut () {
    TypeId::of::<Instance<M>> as fn() -> TypeId as *mut ()
}

impl Slot {
    /// Holds an instance of `M` (equal function pointers are the same function, hence the same
    /// type; a second copy of the same function compares by its result).
    #[inline]
    fn is<M: Model>(&self) -> bool {
        let k = self.kind.load(Relaxed);
        if k == kind_of::<M>() {
            return true;
        }
        if k.is_null() {
            return false;
        }
        // SAFETY: every non-NULL `kind` was stored from a `fn() -> TypeId` in `register`.
        let f = unsafe { std::mem::transmute::<*mut (), fn() -> TypeId>(k) };
        f() == TypeId::of::<Instance<M>>()
    }

    /// The live id `id` is (still) in this word and the instance was not freed.
    #[inline]
    fn live(w: u64, id: u64) -> bool {
        w >> ID_SHIFT == id && w & FREED == 0
    }

    /// Frees the instance of a freed word that nobody holds any more.
    ///
    /// # Safety
    /// The caller made the word freed with no owner and no guest, and `M` is its model.
    unsafe fn dispose<M: Model>(&self) {
        let p = self.inst.swap(ptr::null_mut(), Relaxed) as *mut Instance<M>;
        self.kind.store(ptr::null_mut(), Relaxed);
        self.word.store(0, Release); // vacant: register may fill it again
                                     // SAFETY: `p` came from Box::into_raw in register and nobody else holds it now.
        drop(unsafe { Box::from_raw(p) });
    }
}

/// (slot, id) of a handle this layer could have issued; None for anything else (NULL included).
#[inline]
fn decode(c: sys::fmi2Component) -> Option<(&'static Slot, u64)> {
    let h = c as usize;
    if h & !LOW != HANDLE_BASE {
        return None;
    }
    let id = ((h & LOW) >> SLOT_BITS) as u64;
    (id != 0).then(|| (&SLOTS[h & (CAPACITY - 1)], id))
}

/// A call's hold on an instance: the owner (the instance's lock) or a guest (a refused call
/// that logs through the host).
pub(crate) enum Entry<M: Model> {
    Owner(Owned<M>),
    Busy(Guest<M>),
}

pub(crate) struct Owned<M: Model> {
    slot: &'static Slot,
    inst: *const Instance<M>,
}

pub(crate) struct Guest<M: Model> {
    slot: &'static Slot,
    inst: *const Instance<M>,
}

impl<M: Model> Owned<M> {
    /// The host and the state, for the call that owns the word.
    #[inline]
    pub fn parts(&mut self) -> (&Host, &mut InstanceState<M>) {
        // SAFETY: the instance lives while its word has an owner; BUSY excludes every other
        // owner, and guests only read `host`, which is outside the cell.
        unsafe { (&(*self.inst).host, &mut *(*self.inst).state.get()) }
    }
}

impl<M: Model> Drop for Owned<M> {
    #[inline]
    fn drop(&mut self) {
        if std::thread::panicking() {
            // What a poisoned lock meant: a panic outside the call's own catch_unwind.
            self.parts().1.mode = Mode::Fatal;
        }
        // BUSY is set (this hold set it), so subtracting clears it: one `lock xadd`, no loop.
        let before = self.slot.word.fetch_sub(BUSY, AcqRel);
        if before & FREED != 0 && before & GUESTS == 0 {
            // SAFETY: freed, and this was the last hold on it.
            unsafe { self.slot.dispose::<M>() }
        }
    }
}

impl<M: Model> Guest<M> {
    pub fn host(&self) -> &Host {
        // SAFETY: the instance lives while its word counts this guest.
        unsafe { &(*self.inst).host }
    }
}

impl<M: Model> Drop for Guest<M> {
    fn drop(&mut self) {
        let before = self.slot.word.fetch_sub(1, AcqRel);
        if before & FREED != 0 && before & BUSY == 0 && before & GUESTS == 1 {
            // SAFETY: freed, and this was the last hold on it.
            unsafe { self.slot.dispose::<M>() }
        }
    }
}

impl<M: Model> Instance<M> {
    /// Registers a new instance; its handle is the fmi2Component the host gets. Err when
    /// [`CAPACITY`] instances are alive or the ids are used up (never in practice: 2^40).
    pub fn register(host: Host, state: InstanceState<M>) -> Result<sys::fmi2Component, String> {
        let id = NEXT_ID.fetch_add(1, Relaxed);
        if id > MAX_ID {
            return Err("this process has used up its instance handles".into());
        }
        let free = (0..CAPACITY).map(|k| &SLOTS[probe(k)]).position(|s| {
            s.word.load(Relaxed) == 0 && s.word.compare_exchange(0, FREED, Acquire, Relaxed).is_ok()
        });
        let Some(k) = free else {
            return Err(format!(
                "{CAPACITY} instances of this FMU are alive; free one first"
            ));
        };
        let (i, inst) = (
            probe(k),
            Instance {
                host,
                state: UnsafeCell::new(state),
            },
        );
        let s = &SLOTS[i];
        s.inst
            .store(Box::into_raw(Box::new(inst)) as *mut (), Relaxed);
        s.kind.store(kind_of::<M>(), Relaxed);
        s.word.store(id << ID_SHIFT, Release);
        Ok((HANDLE_BASE | (id as usize) << SLOT_BITS | i) as sys::fmi2Component)
    }

    /// The live instance of model `M` behind `c`: owned (locked) if no call holds it, else as a
    /// guest; None for NULL, a freed, foreign or never-issued pointer, or an instance of another
    /// model. `c` is only compared, never read through.
    #[inline]
    pub fn enter(c: sys::fmi2Component) -> Option<Entry<M>> {
        let (slot, id) = decode(c)?;
        let mut w = slot.word.load(Acquire);
        if !Slot::live(w, id) || !slot.is::<M>() {
            return None;
        }
        loop {
            let next = match w & BUSY {
                0 => w | BUSY,
                _ if w & GUESTS == GUESTS => return None,
                _ => w + 1,
            };
            match slot.word.compare_exchange_weak(w, next, AcqRel, Acquire) {
                Ok(_) => break,
                Err(now) if Slot::live(now, id) => w = now,
                Err(_) => return None,
            }
        }
        // The id matched when the word was taken, so `inst` is that instance (stored before the
        // word was published with Release, read after the Acquire above).
        let inst = slot.inst.load(Relaxed) as *const Instance<M>;
        Some(match w & BUSY {
            0 => Entry::Owner(Owned { slot, inst }),
            _ => Entry::Busy(Guest { slot, inst }),
        })
    }

    /// fmi2FreeInstance: unregisters `c` if it is a live instance of `M` (else nothing happens).
    /// The instance and its FMU states are freed now, or when the last call still holding it
    /// returns.
    pub fn free(c: sys::fmi2Component) {
        let Some((slot, id)) = decode(c) else { return };
        let mut w = slot.word.load(Acquire);
        while Slot::live(w, id) && slot.is::<M>() {
            match slot
                .word
                .compare_exchange_weak(w, w | FREED, AcqRel, Acquire)
            {
                Ok(_) if w & (BUSY | GUESTS) == 0 => {
                    // SAFETY: freed by this call while nobody held it.
                    return unsafe { slot.dispose::<M>() };
                }
                Ok(_) => return,
                Err(now) => w = now,
            }
        }
    }
}
