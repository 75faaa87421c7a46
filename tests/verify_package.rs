//! When `verify` repackages the FMU: missing, or older than the library or the XML.

use std::fs::File;
use std::time::{Duration, SystemTime};

use vehicle_body::verify::fmu_file::{Packaging, stale_reason};

fn file_at(path: &std::path::Path, t: SystemTime) {
    let f = File::create(path).unwrap();
    f.set_modified(t).unwrap();
}

#[test]
fn stale_when_missing_or_older_than_library_or_xml() {
    let dir = tempfile::tempdir().unwrap();
    let (fmu, lib, xml) = (
        dir.path().join("VehicleBody.fmu"),
        dir.path().join("libvehicle_body.so"),
        dir.path().join("modelDescription.xml"),
    );
    let t0 = SystemTime::now() - Duration::from_secs(3600);
    let later = |s| t0 + Duration::from_secs(s);
    file_at(&lib, t0);
    file_at(&xml, t0);
    assert!(
        stale_reason(&fmu, &lib, &xml)
            .unwrap()
            .contains("did not exist")
    );
    file_at(&fmu, later(10));
    assert_eq!(stale_reason(&fmu, &lib, &xml), None, "fresh");
    file_at(&lib, later(20));
    assert!(
        stale_reason(&fmu, &lib, &xml)
            .unwrap()
            .starts_with("the library")
    );
    file_at(&fmu, later(30));
    file_at(&xml, later(40));
    assert!(
        stale_reason(&fmu, &lib, &xml)
            .unwrap()
            .starts_with("modelDescription.xml")
    );
    assert!(
        Packaging::CargoUnavailable("no cargo".into())
            .describe()
            .contains("using the existing FMU")
    );
}
