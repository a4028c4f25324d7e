//! Candidate specs for a *safe* demo, compiled by this crate's `build.rs` from `sim/specs/`:
//! the seed's `fetch_seed.yaml` with only `obstacles.cbf_stages` (M) and
//! `obstacles.slack_weight` (alpha2) changed. Names: `m<M>` and `w<alpha2>` (`w1e3` omitted).
//! The chosen one, M = 10 and alpha2 = 1e5, is `generated/specs/fetch_safe.yaml`
//! (`mpc_generated::FetchSafe`).

include!(concat!(env!("OUT_DIR"), "/mpc/fetch_safe_m10.rs"));
include!(concat!(env!("OUT_DIR"), "/mpc/fetch_safe_m20.rs"));
include!(concat!(env!("OUT_DIR"), "/mpc/fetch_safe_m5_w1e5.rs"));
include!(concat!(env!("OUT_DIR"), "/mpc/fetch_safe_m20_w1e5.rs"));

pub use fetch_safe_m10::FetchSafeM10;
pub use fetch_safe_m20::FetchSafeM20;
pub use fetch_safe_m20_w1e5::FetchSafeM20W1e5;
pub use fetch_safe_m5_w1e5::FetchSafeM5W1e5;
