//! The [`export_controller!`](crate::export_controller) macro and its runtime support.

/// Exports a [`Controller`](crate::Controller) type as an armbench WebAssembly module (ABI
/// version 1, see the `armbench-controller-abi` crate).
///
/// ```text
/// armbench_sdk::export_controller!(Type, constructor_expression);
/// armbench_sdk::export_controller!(Type, constructor_expression, no_panic_handler);
/// ```
///
/// Write it once, at the top level of a `cdylib` crate. When the crate is built for
/// `wasm32`, it defines:
///
/// - `armbench_abi_version() -> i32`, returning [`ABI_VERSION`](crate::abi::ABI_VERSION);
/// - `armbench_init()`, which evaluates `constructor_expression` and stores the controller
///   in a static, replacing any earlier one;
/// - `step(y: f64) -> f64`, which calls [`Controller::step`](crate::Controller::step) on the
///   stored controller;
/// - unless `no_panic_handler` is given, and not under `cfg(test)`: the crate's
///   `#[panic_handler]`, which executes the WebAssembly `unreachable` instruction, so a panic
///   is a trap (the judge then disqualifies the entry, naming the run and the sample). The
///   crate must then be `no_std` on wasm32 (`#![cfg_attr(target_arch = "wasm32", no_std)]`);
///   a crate that uses `std` on wasm32 gets std's panic handler and must pass
///   `no_panic_handler`.
///
/// **Construction is lazy.** The constructor runs in `armbench_init`, which the judge calls
/// once per run before the first `step`, under the generous setup fuel budget, so it may do
/// real design work (filter design with `sin`/`tan`, a Riccati iteration, ...) and need not
/// be a `const fn`. If a host does not call `armbench_init`, the first `step` constructs the
/// controller instead (then on the first step's fuel budget). Either way each run's fresh
/// instance starts from a freshly constructed controller.
///
/// On other targets (your native `cargo test`) the macro exports nothing; it only
/// type-checks that `Type` implements `Controller` and that the expression has type `Type`.
///
/// ```
/// use armbench_sdk::{Controller, Pid, TS};
///
/// pub struct OnAngle(Pid);
///
/// impl Controller for OnAngle {
///     fn step(&mut self, y: f64) -> f64 {
///         self.0.step(0.0 - y)
///     }
/// }
///
/// armbench_sdk::export_controller!(OnAngle, OnAngle(Pid::new(12.0, 30.0, 0.0, TS)));
/// # fn main() {}
/// ```
#[macro_export]
macro_rules! export_controller {
    ($ty:ty, $ctor:expr, no_panic_handler $(,)?) => {
        $crate::__export_controller_without_panic_handler!($ty, $ctor);
    };
    ($ty:ty, $ctor:expr $(,)?) => {
        $crate::__export_controller_without_panic_handler!($ty, $ctor);

        #[cfg(all(target_arch = "wasm32", not(test)))]
        #[panic_handler]
        fn __armbench_panic_handler(_: &::core::panic::PanicInfo<'_>) -> ! {
            ::core::arch::wasm32::unreachable()
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __export_controller_without_panic_handler {
    ($ty:ty, $ctor:expr) => {
        const _: () = {
            #[allow(dead_code)]
            fn __armbench_construct() -> $ty {
                $ctor
            }

            // Native: check the types only.
            #[cfg(not(target_arch = "wasm32"))]
            const _: fn(&mut $ty, f64) -> f64 = <$ty as $crate::Controller>::step;

            #[cfg(target_arch = "wasm32")]
            static __ARMBENCH_CONTROLLER: $crate::__private::ControllerSlot<$ty> =
                $crate::__private::ControllerSlot::new();

            #[cfg(target_arch = "wasm32")]
            #[unsafe(no_mangle)]
            extern "C" fn armbench_abi_version() -> i32 {
                $crate::abi::ABI_VERSION
            }

            #[cfg(target_arch = "wasm32")]
            #[unsafe(no_mangle)]
            extern "C" fn armbench_init() {
                // SAFETY: only the host calls the exports (they cannot be named from Rust:
                // they live in this anonymous const block), one call at a time.
                unsafe { __ARMBENCH_CONTROLLER.init(__armbench_construct) }
            }

            #[cfg(target_arch = "wasm32")]
            #[unsafe(no_mangle)]
            extern "C" fn step(y: f64) -> f64 {
                // SAFETY: as for `armbench_init`.
                unsafe { __ARMBENCH_CONTROLLER.step(__armbench_construct, y) }
            }
        };
    };
}

/// Support for the macro's expansion; not a public API.
#[doc(hidden)]
pub mod __private {
    #[cfg(target_arch = "wasm32")]
    pub use slot::ControllerSlot;

    #[cfg(target_arch = "wasm32")]
    mod slot {
        use core::cell::UnsafeCell;

        use crate::Controller;

        /// The one controller of a module instance, constructed on first use.
        pub struct ControllerSlot<T>(UnsafeCell<Option<T>>);

        // SAFETY: wasm32 without the `atomics` feature has a single thread, so the slot is
        // never shared between threads. Exclusive access within that thread is the callers'
        // promise (see `init` and `step`).
        #[cfg(not(target_feature = "atomics"))]
        unsafe impl<T> Sync for ControllerSlot<T> {}

        impl<T: Controller> ControllerSlot<T> {
            #[allow(clippy::new_without_default)]
            pub const fn new() -> Self {
                ControllerSlot(UnsafeCell::new(None))
            }

            /// (Re)constructs the controller.
            ///
            /// # Safety
            /// No other call of `init` or `step` on this slot may be running (no re-entrancy).
            #[inline]
            pub unsafe fn init(&self, construct: fn() -> T) {
                // SAFETY: exclusive access, by the caller's promise.
                unsafe { *self.0.get() = Some(construct()) }
            }

            /// One step of the controller, constructing it first if `init` was never called.
            ///
            /// # Safety
            /// As for [`init`](Self::init).
            #[inline]
            pub unsafe fn step(&self, construct: fn() -> T, y: f64) -> f64 {
                // SAFETY: exclusive access, by the caller's promise.
                let slot = unsafe { &mut *self.0.get() };
                slot.get_or_insert_with(construct).step(y)
            }
        }
    }
}
