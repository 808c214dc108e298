#![no_main]
#[global_allocator]
static A: kairos_fuzz::Capped = kairos_fuzz::Capped;
libfuzzer_sys::fuzz_target!(|d: &[u8]| kairos_fuzz::mcap_recover(d));
