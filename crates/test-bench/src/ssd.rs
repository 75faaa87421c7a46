//! SSP 1.0 text: `SystemStructure.ssd` and `.ssv` parameter sets, in the one form that both
//! fmpy 0.3.32 (`fmpy.ssp`) and libcosim 0.0.6 (`libcosimpy`) read and that validates against
//! the SSP 1.0 schemas shipped in fmpy's package:
//!
//! - The prefixes `ssd:`, `ssc:`, `ssv:` and `osp:` exactly, all declared on the root element
//!   and no default namespace: libcosim matches the prefixes literally (boost::property_tree) and
//!   reads an `xmlns:osp` on `osp:Algorithm` as an algorithm ("Unknown algorithm: <xmlattr>").
//! - Every connector carries its type element (`<ssc:Real/>`): libcosim refuses one without.
//! - Parameter names are the bare FMU variable names (`m`, not `body.m`).
//! - The step size is in `DefaultExperiment` as the OSP annotation
//!   `osp:FixedStepAlgorithm baseStepSize`: without a step size libcosim crashes (SIGSEGV).
//! - No Enumeration anywhere: libcosim aborts the process on an `ssc:Enumeration` connector or
//!   an `ssv:Enumeration` value.

use std::fmt::Write as _;

use fmi2_schema::Value;

/// `kind` of a connector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Input,
    Output,
    Parameter,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Input => "input",
            Kind::Output => "output",
            Kind::Parameter => "parameter",
        }
    }
}

/// One `<ssd:Connector>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Connector {
    pub name: String,
    pub kind: Kind,
    /// `Real`, `Integer`, `Boolean` or `String`.
    pub ty: &'static str,
}

/// One `<ssd:Component>`: an FMU in the archive and the `.ssv` file that binds its parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    /// The instance name (no name may be a prefix of another: fmpy matches parameters by
    /// prefix).
    pub name: String,
    /// The FMU's path in the archive, `resources/Name.fmu`.
    pub source: String,
    pub connectors: Vec<Connector>,
    /// The `.ssv` file's path in the archive, if the component has parameters bound.
    pub parameter_binding: Option<String>,
}

/// One `<ssd:Connection>`: `(element, connector)` to `(element, connector)`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Connection {
    pub start: (String, String),
    pub end: (String, String),
}

/// The system of an `.ssd`.
#[derive(Clone, Debug, PartialEq)]
pub struct System {
    pub name: String,
    pub description: String,
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    pub start_time: f64,
    pub stop_time: f64,
    /// The fixed communication step, s (the OSP annotation).
    pub step_size: f64,
}

/// `&`, `<`, `>`, `"` escaped for an attribute value.
pub fn attr(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const NAMESPACES: &str = "xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
xmlns:osp=\"http://opensimulationplatform.com/SSP/OSPAnnotations\"";

/// `SystemStructure.ssd` for `sys`.
pub fn ssd_xml(sys: &System) -> String {
    let mut x = String::new();
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        x,
        "<ssd:SystemStructureDescription {NAMESPACES} version=\"1.0\" name=\"{}\" \
         description=\"{}\" generationTool=\"vehicle-body (Rust)\">",
        attr(&sys.name),
        attr(&sys.description)
    );
    let _ = writeln!(x, "  <ssd:System name=\"{}\">", attr(&sys.name));
    let _ = writeln!(x, "    <ssd:Elements>");
    for c in &sys.components {
        let _ = writeln!(
            x,
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" \
             source=\"{}\">",
            attr(&c.name),
            attr(&c.source)
        );
        let _ = writeln!(x, "        <ssd:Connectors>");
        for k in &c.connectors {
            let _ = writeln!(
                x,
                "          <ssd:Connector name=\"{}\" kind=\"{}\"><ssc:{}/></ssd:Connector>",
                attr(&k.name),
                k.kind.name(),
                k.ty
            );
        }
        let _ = writeln!(x, "        </ssd:Connectors>");
        if let Some(ssv) = &c.parameter_binding {
            let _ = writeln!(x, "        <ssd:ParameterBindings>");
            let _ = writeln!(
                x,
                "          <ssd:ParameterBinding source=\"{}\"/>",
                attr(ssv)
            );
            let _ = writeln!(x, "        </ssd:ParameterBindings>");
        }
        let _ = writeln!(x, "      </ssd:Component>");
    }
    let _ = writeln!(x, "    </ssd:Elements>");
    let _ = writeln!(x, "    <ssd:Connections>");
    for k in &sys.connections {
        let _ = writeln!(
            x,
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" \
             endConnector=\"{}\"/>",
            attr(&k.start.0),
            attr(&k.start.1),
            attr(&k.end.0),
            attr(&k.end.1)
        );
    }
    let _ = writeln!(x, "    </ssd:Connections>");
    let _ = writeln!(x, "  </ssd:System>");
    let _ = writeln!(
        x,
        "  <ssd:DefaultExperiment startTime=\"{:?}\" stopTime=\"{:?}\">\n    <ssd:Annotations>\n      \
         <ssc:Annotation type=\"com.opensimulationplatform\">\n        <osp:Algorithm>\n          \
         <osp:FixedStepAlgorithm baseStepSize=\"{:?}\"/>\n        </osp:Algorithm>\n      \
         </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>",
        sys.start_time, sys.stop_time, sys.step_size
    );
    let _ = writeln!(x, "</ssd:SystemStructureDescription>");
    x
}

/// A `.ssv` file: the parameter set `name` with `(variable, value)` pairs (no Enumeration:
/// Enumeration variables are bound as Integer).
pub fn ssv_xml(name: &str, parameters: &[(String, Value)]) -> String {
    let mut x = String::new();
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        x,
        "<ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
         xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" version=\"1.0\" \
         name=\"{}\">",
        attr(name)
    );
    let _ = writeln!(x, "  <ssv:Parameters>");
    for (p, v) in parameters {
        let _ = writeln!(
            x,
            "    <ssv:Parameter name=\"{}\"><ssv:{} value=\"{}\"/></ssv:Parameter>",
            attr(p),
            v.variable_type().name(),
            attr(&v.to_string())
        );
    }
    let _ = writeln!(x, "  </ssv:Parameters>");
    let _ = writeln!(x, "</ssv:ParameterSet>");
    x
}
