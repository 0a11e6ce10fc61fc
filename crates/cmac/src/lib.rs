//! CMAC learners for fitted Q iteration: the LMS CMAC, the averager A-CMAC, the AE-CMAC and an exact-mean CMAC.
//!
//! Planned: see `docs/ARCHITECTURE.md`. This crate is being built.
