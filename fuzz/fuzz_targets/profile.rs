//! Any bytes as a profile CSV: parsing must give a profile or an error naming the line, and a
//! profile that parses must evaluate to finite `n` and `dn/dh` everywhere, in and beyond it.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mirage_core::field::Profile;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(profile) = Profile::from_csv(text, "fuzz.csv") else {
        return;
    };
    for h in [-1e4, -1.0, 0.0, 0.37, 2.0, 55.5, 1e3, 1e5] {
        let (n, dn) = profile.index::<f64>(h);
        assert!(
            n.is_finite() && dn.is_finite(),
            "n({h}) = {n}, dn/dh = {dn}"
        );
    }
});
