#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| seeker_system::fuzz::toml_config(data));
