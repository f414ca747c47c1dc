//! Output files: atomic writes, resumable CSV streams, VTK (.vtu + .pvd) for ParaView.
//!
//! Nothing is half-written: one-shot files go to `NAME.part` and are renamed into place;
//! streamed CSVs grow as `NAME.part` during the run (their lengths are recorded in each
//! checkpoint, so a resumed run truncates them to the checkpoint and continues) and are
//! renamed when the run completes.
use crate::diagnostics::energy::EnergyReport;
use crate::engine::simulation::Simulation;
use crate::error::{DemError, Result};
use crate::geometry::walls::Shape;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use stage::{atomic_write, part_path};

/// A CSV stream written as `NAME.part` and renamed to `NAME` by [`CsvStream::finish`].
pub struct CsvStream {
    path: PathBuf,
    writer: csv::Writer<BufWriter<File>>,
}

impl CsvStream {
    /// Start a new stream with its header, or reopen one truncated to `resume_len` bytes.
    pub fn open(path: &Path, header: &[&str], resume_len: Option<u64>) -> Result<Self> {
        let tmp = part_path(path);
        let file = match resume_len {
            Some(len) => {
                let mut f = OpenOptions::new()
                    .write(true)
                    .open(&tmp)
                    .map_err(|e| DemError::io(&tmp, e))?;
                f.set_len(len).map_err(|e| DemError::io(&tmp, e))?;
                f.seek(SeekFrom::End(0))
                    .map_err(|e| DemError::io(&tmp, e))?;
                f
            }
            None => File::create(&tmp).map_err(|e| DemError::io(&tmp, e))?,
        };
        let mut writer = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(BufWriter::new(file));
        if resume_len.is_none() {
            writer.write_record(header).map_err(|e| csv_err(&tmp, e))?;
        }
        Ok(CsvStream {
            path: path.to_path_buf(),
            writer,
        })
    }

    pub fn row<I, S>(&mut self, fields: I) -> Result<()>
    where
        I: IntoIterator<Item = S>,
        S: AsRef<[u8]>,
    {
        self.writer
            .write_record(fields)
            .map_err(|e| csv_err(&self.path, e))
    }

    /// Flush and return the byte length written so far.
    pub fn flush_len(&mut self) -> Result<u64> {
        self.writer
            .flush()
            .map_err(|e| DemError::io(&self.path, e))?;
        let f = self.writer.get_ref().get_ref();
        f.sync_data().map_err(|e| DemError::io(&self.path, e))?;
        f.metadata()
            .map(|m| m.len())
            .map_err(|e| DemError::io(&self.path, e))
    }

    pub fn finish(mut self) -> Result<PathBuf> {
        self.flush_len()?;
        std::fs::rename(part_path(&self.path), &self.path)
            .map_err(|e| DemError::io(&self.path, e))?;
        Ok(self.path)
    }
}

fn csv_err(path: &Path, e: csv::Error) -> DemError {
    DemError::io(path, std::io::Error::other(e.to_string()))
}

pub const PARTICLE_HEADER: [&str; 15] = [
    "step", "time_s", "id", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s",
    "wy_rad_s", "wz_rad_s", "fx_n", "fy_n", "fz_n",
];

pub const ENERGY_HEADER: [&str; 11] = [
    "step",
    "time_s",
    "kinetic_j",
    "rotational_j",
    "elastic_j",
    "gravity_j",
    "load_j",
    "external_work_j",
    "dissipated_j",
    "mechanical_j",
    "contacts",
];

pub const WALL_HEADER: [&str; 13] = [
    "step", "time_s", "body", "kind", "fx_n", "fy_n", "fz_n", "dx_m", "dy_m", "dz_m", "vx_m_s",
    "vy_m_s", "vz_m_s",
];

/// Append one row per particle, in id order.
pub fn particle_rows(out: &mut CsvStream, sim: &Simulation) -> Result<()> {
    let p = &sim.particles;
    let (step, time) = (sim.step.to_string(), sim.time.to_string());
    for &k in &p.index_of_id() {
        let k = k as usize;
        let mut rec: Vec<String> = Vec::with_capacity(15);
        rec.push(step.clone());
        rec.push(time.clone());
        rec.push(p.id[k].to_string());
        for v in [&p.pos[k], &p.vel[k], &p.omega[k], &p.force[k]] {
            rec.extend(v.iter().map(|c| c.to_string()));
        }
        out.row(&rec)?;
    }
    Ok(())
}

pub fn energy_row(out: &mut CsvStream, sim: &Simulation, e: &EnergyReport) -> Result<()> {
    let (pairs, walls) = sim.contact_counts();
    out.row([
        sim.step.to_string(),
        sim.time.to_string(),
        e.kinetic_j.to_string(),
        e.rotational_j.to_string(),
        e.elastic_j.to_string(),
        e.gravity_j.to_string(),
        e.load_j.to_string(),
        e.external_work_j.to_string(),
        e.dissipated_j.to_string(),
        e.mechanical_j().to_string(),
        (pairs + walls).to_string(),
    ])
}

pub fn wall_rows(out: &mut CsvStream, sim: &Simulation) -> Result<()> {
    let kinds = sim
        .walls
        .iter()
        .map(|w| match w.shape {
            Shape::Plane { .. } => "plane",
            Shape::Disc { .. } => "disc",
            Shape::Cylinder { .. } => "cylinder",
        })
        .chain(sim.groups.iter().map(|_| "group"));
    for (b, kind) in sim.bodies().zip(kinds) {
        let v = b.current_velocity();
        let mut rec = vec![
            sim.step.to_string(),
            sim.time.to_string(),
            b.name.clone(),
            kind.to_string(),
        ];
        for c in b.force.iter().chain(b.displacement.iter()).chain(v.iter()) {
            rec.push(c.to_string());
        }
        out.row(&rec)?;
    }
    Ok(())
}

/// Particles as VTK vertices with their state as point data (ParaView: Glyph by radius_m).
pub fn write_vtu(path: &Path, sim: &Simulation) -> Result<()> {
    use vtkio::model::*;
    let p = &sim.particles;
    let order = p.index_of_id();
    let n = p.len() as u64;
    let gather3 = |v: &Vec<crate::Vec3>| -> Vec<f64> {
        order
            .iter()
            .flat_map(|&k| v[k as usize].iter().copied())
            .collect()
    };
    let piece = UnstructuredGridPiece {
        points: IOBuffer::F64(gather3(&p.pos)),
        cells: Cells {
            cell_verts: VertexNumbers::XML {
                connectivity: (0..n).collect(),
                offsets: (1..=n).collect(),
            },
            types: vec![CellType::Vertex; n as usize],
        },
        data: Attributes {
            point: vec![
                Attribute::scalars("id", 1).with_data(
                    order
                        .iter()
                        .map(|&k| p.id[k as usize])
                        .collect::<Vec<u32>>(),
                ),
                Attribute::scalars("radius_m", 1).with_data(
                    order
                        .iter()
                        .map(|&k| p.radius[k as usize])
                        .collect::<Vec<f64>>(),
                ),
                Attribute::vectors("velocity_m_s").with_data(gather3(&p.vel)),
                Attribute::vectors("omega_rad_s").with_data(gather3(&p.omega)),
                Attribute::vectors("force_n").with_data(gather3(&p.force)),
                Attribute::scalars("group", 1).with_data(
                    order
                        .iter()
                        .map(|&k| p.group[k as usize])
                        .collect::<Vec<u32>>(),
                ),
            ],
            cell: vec![],
        },
    };
    write_piece(path, format!("dem step {}", sim.step), piece)
}

/// The walls at the current time as polygons (VTK unstructured grid; cell data `wall`:
/// the wall's index in the scene). Planes are drawn as discs of radius `plane_extent_m`.
pub fn write_walls_vtu(path: &Path, sim: &Simulation, plane_extent_m: f64) -> Result<()> {
    use vtkio::model::*;
    let (mut points, mut connectivity, mut offsets, mut wall) = (vec![], vec![], vec![], vec![]);
    for (w, wl) in sim.walls.iter().enumerate() {
        let m = wl.placed(sim.time).surface_mesh(plane_extent_m, 64);
        let base = (points.len() / 3) as u64;
        points.extend(m.points.iter().flat_map(|x| x.iter().copied()));
        for poly in &m.polygons {
            connectivity.extend(poly.iter().map(|&k| base + k as u64));
            offsets.push(connectivity.len() as u64);
            wall.push(w as u32);
        }
    }
    let piece = UnstructuredGridPiece {
        points: IOBuffer::F64(points),
        cells: Cells {
            cell_verts: VertexNumbers::XML {
                connectivity,
                offsets,
            },
            types: vec![CellType::Polygon; wall.len()],
        },
        data: Attributes {
            point: vec![],
            cell: vec![Attribute::scalars("wall", 1).with_data(wall)],
        },
    };
    write_piece(path, format!("dem walls step {}", sim.step), piece)
}

/// One unstructured-grid piece as an XML .vtu, atomically.
fn write_piece(
    path: &Path,
    title: String,
    piece: vtkio::model::UnstructuredGridPiece,
) -> Result<()> {
    use vtkio::model::*;
    let vtk = Vtk {
        version: Version::new((1, 0)),
        title,
        byte_order: ByteOrder::LittleEndian,
        data: DataSet::inline(piece),
        file_path: None,
    };
    let mut buf = Vec::new();
    vtk.write_xml(&mut buf)
        .map_err(|e| DemError::io(path, std::io::Error::other(e.to_string())))?;
    Ok(atomic_write(path, &buf)?)
}

/// ParaView collection file listing the .vtu series with their times.
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> Result<()> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    for (t, f) in entries {
        s.push_str(&format!(
            "  <DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{f}\"/>\n"
        ));
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    Ok(atomic_write(path, s.as_bytes())?)
}
