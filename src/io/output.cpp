#include "spamguv/io/output.hpp"

#include "spamguv/core/checks.hpp"
#include "spamguv/core/common.hpp"
#include "spamguv/core/errors.hpp"

#include <petscviewerhdf5.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace spamguv {

PetscErrorCode OutputParams::SetFromOptions(MPI_Comm comm) {
  char buf[PETSC_MAX_PATH_LEN];
  PetscBool ow = overwrite ? PETSC_TRUE : PETSC_FALSE;
  PetscFunctionBeginUser;
  PetscCall(PetscStrncpy(buf, file.c_str(), sizeof(buf)));
  PetscOptionsBegin(comm, nullptr, "Output", "spamguv");
  PetscCall(PetscOptionsString(
      "-out_file", "HDF5 series of the particle fields, with FILE.xmf beside it (empty: none)",
      nullptr, buf, buf, sizeof(buf), nullptr));
  PetscCall(PetscOptionsReal(
      "-out_interval", "Simulated time between outputs, also written at the start and the end [us]",
      nullptr, interval, &interval, nullptr));
  PetscCall(OptionsBoolChecked(PetscOptionsObject, "-out_overwrite",
                               "Replace an existing -out_file", ow, &ow, nullptr));
  PetscOptionsEnd();
  file = buf;
  overwrite = ow;
  PetscCall(CheckPositive(comm, "-out_interval", interval, "us"));
  PetscFunctionReturn(0);
}

PetscErrorCode Provenance::Write(PetscViewer v, const std::string &prefix) const {
  char *options;
  PetscMPIInt size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(PetscObjectComm((PetscObject)v), &size));
  PetscCall(PetscOptionsGetAll(nullptr, &options));
  std::vector<std::pair<std::string, std::string>> texts_all = {{"program", "spamguv"},
                                                                {"version", SPAMGUV_VERSION},
                                                                {"revision", Revision()},
                                                                {"options", options}};
  PetscCall(PetscFree(options));
  texts_all.insert(texts_all.end(), texts.begin(), texts.end());
  for (const auto &[name, value] : texts_all)
    PetscCall(PetscViewerHDF5WriteAttribute(v, "/", (prefix + name).c_str(), PETSC_STRING,
                                            value.c_str()));
  const PetscInt ranks = size;
  PetscCall(PetscViewerHDF5WriteAttribute(v, "/", (prefix + "ranks").c_str(), PETSC_INT, &ranks));
  for (const auto &[name, value] : numbers)
    PetscCall(PetscViewerHDF5WriteAttribute(v, "/", (prefix + name).c_str(), PETSC_REAL, &value));
  PetscFunctionReturn(0);
}

PetscErrorCode Schedule::Due(TS ts, double t, double previous, bool *due) const {
  TSConvergedReason reason;
  PetscFunctionBeginUser;
  PetscCall(TSGetConvergedReason(ts, &reason));
  const bool last = reason < 0 || (reason > 0 && t >= end - 1e-9 * interval);
  *due = (t >= next - 1e-9 * interval || last) && t > previous;
  PetscFunctionReturn(0);
}

PetscErrorCode Schedule::EndFrom(TS ts) {
  PetscReal tmax;
  PetscFunctionBeginUser;
  PetscCall(TSGetMaxTime(ts, &tmax));
  end = tmax;
  PetscFunctionReturn(0);
}

void Schedule::Advance(double t) {
  next = interval * (std::floor(t / interval + 1e-9) + 1.0);
}

std::string XdmfPath(const std::string &h5) {
  for (const std::string ext : {".h5", ".hdf5"})
    if (h5.size() > ext.size() && h5.compare(h5.size() - ext.size(), ext.size(), ext) == 0)
      return h5.substr(0, h5.size() - ext.size()) + ".xmf";
  return h5 + ".xmf";
}

OutputSeries::~OutputSeries() {
  VecDestroy(&time_);
}

void OutputSeries::AddField(Vec v, bool varies) {
  const char *name;
  PetscInt bs;
  PetscObjectGetName((PetscObject)v, &name);
  VecGetBlockSize(v, &bs);
  fields_.push_back({v, name, bs, varies});
}

void OutputSeries::SetSurface(Triangulate triangulate, bool varies) {
  triangulate_ = std::move(triangulate);
  surface_varies_ = varies;
}

PetscErrorCode OutputSeries::Attach(TS ts, Prepare prepare, const OutputCursor *resume, double t0) {
  MPI_Comm comm = PetscObjectComm((PetscObject)ts);
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  if (!enabled()) PetscFunctionReturn(0);
  PetscCheck(!fields_.empty(), comm, PETSC_ERR_ARG_WRONGSTATE, "An output series needs fields");
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCall(VecGetSize(fields_[0].v, &n_));
  n_ /= fields_[0].bs;
  prepare_ = std::move(prepare);
  schedule_.interval = op_.interval;
  PetscCall(schedule_.EndFrom(ts));
  if (resume) {
    PetscCall(ReadTimes(comm, resume->count));
    schedule_.next = resume->next;
    created_ = resume->count > 0;
    resumed_ = created_;
  } else {
    PetscCall(CheckOnRoot(comm, PETSC_ERR_FILE_OPEN, [&]() -> std::string {
      if (op_.overwrite || access(op_.file.c_str(), F_OK) != 0) return "";
      return "Option -out_file " + op_.file +
             ": the file exists; give -out_overwrite to replace it";
    }));
    PetscCall(CheckWritable(comm, op_.file, "-out_file"));
    schedule_.next = t0;
  }
  PetscCall(VecCreateMPI(comm, rank ? 0 : 1, 1, &time_));
  PetscCall(PetscObjectSetName((PetscObject)time_, "time"));
  PetscCall(TSMonitorSet(ts, Callback, this, nullptr));
  PetscFunctionReturn(0);
}

// The output times already in the file (rank 0 reads them, every rank gets them).
PetscErrorCode OutputSeries::ReadTimes(MPI_Comm comm, PetscInt count) {
  PetscMPIInt rank;
  long long have = -1, mesh[2] = {-1, -1}; // triangles, points in the file (-1: none)
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  times_.clear();
  if (!rank) {
    QuietHdf5 quiet;
    const hid_t f = H5Fopen(op_.file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t d = f >= 0 ? H5Dopen2(f, "/time", H5P_DEFAULT) : -1;
    for (int k = 0; k < 2 && f >= 0; ++k) { // the topology the series was started with
      const hid_t m = H5Dopen2(f, k ? "/static/connectivity" : "/static/triangles", H5P_DEFAULT);
      if (m < 0) continue;
      const hid_t s = H5Dget_space(m);
      hsize_t dims[2] = {0, 0};
      if (H5Sget_simple_extent_ndims(s) == 2 && H5Sget_simple_extent_dims(s, dims, nullptr) == 2)
        mesh[k] = (long long)dims[0];
      H5Sclose(s);
      H5Dclose(m);
    }
    if (d >= 0) {
      const hid_t s = H5Dget_space(d);
      const hssize_t n = H5Sget_simple_extent_npoints(s);
      times_.resize(n > 0 ? n : 0);
      if (n >= 0 &&
          H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, times_.data()) >= 0)
        have = n;
      H5Sclose(s);
      H5Dclose(d);
    }
    if (f >= 0) H5Fclose(f);
  }
  PetscCallMPI(MPI_Bcast(&have, 1, MPI_LONG_LONG, 0, comm));
  PetscCheck(have >= count, comm, PETSC_ERR_FILE_UNEXPECTED,
             "Option -out_file %s: the checkpoint continues this series after %" PetscInt_FMT
             " outputs, but the file %s; give another -out_file to start a new series",
             op_.file.c_str(), count,
             have < 0 ? "has no readable /time dataset" : ("has " + std::to_string(have)).c_str());
  times_.resize(count);
  PetscCallMPI(MPI_Bcast(times_.data(), (int)count, MPI_DOUBLE, 0, comm));
  // the series goes on with the topology it has (a restart keeps the membrane where it was)
  PetscCallMPI(MPI_Bcast(mesh, 2, MPI_LONG_LONG, 0, comm));
  meshes_.clear();
  if (mesh[0] > 0)
    meshes_.push_back({"static/triangles", (PetscInt)mesh[0]});
  else if (mesh[1] >= 0)
    meshes_.push_back({"static/connectivity", 0});
  points_written_ = mesh[1] >= 0;
  grid_mesh_.assign(count, 0);
  PetscFunctionReturn(0);
}

PetscErrorCode OutputSeries::Callback(TS ts, PetscInt, PetscReal t, Vec u, void *ctx) {
  auto *o = static_cast<OutputSeries *>(ctx);
  bool due = false;
  PetscFunctionBeginUser;
  PetscCall(o->schedule_.Due(ts, t, o->times_.empty() ? -INFINITY : o->times_.back(), &due));
  if (!due) PetscFunctionReturn(0);
  PetscCall(PetscLogEventBegin(kEvents.output, 0, 0, 0, 0));
  char kept[128];
  std::snprintf(kept, sizeof(kept), "the series keeps its %zu earlier outputs", o->times_.size());
  PetscCall(GuardedWrite(PetscObjectComm((PetscObject)ts), "-out_file", o->op_.file, kept,
                         [&]() { return o->Write(PetscObjectComm((PetscObject)ts), t, u); }));
  o->schedule_.Advance(t);
  PetscCall(PetscLogEventEnd(kEvents.output, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

// The topology of the output about to be written: the last one on a static membrane, else the
// triangles made now (the last ones again when they did not change). *dataset and *write: what
// must be written for it ("" when the file has it).
PetscErrorCode OutputSeries::NextMesh(MPI_Comm comm, std::vector<PetscInt> *write,
                                      std::string *dataset) {
  PetscFunctionBeginUser;
  write->clear();
  dataset->clear();
  if (!meshes_.empty() && !surface_varies_) {
    grid_mesh_.push_back(grid_mesh_.empty() ? 0 : grid_mesh_.back());
    PetscFunctionReturn(0);
  }
  std::string why;
  std::vector<PetscInt> tri;
  if (triangulate_)
    PetscCall(triangulate_(&tri, &why));
  else
    why = "no surface was given";
  PetscInt mine = (PetscInt)tri.size() / 3, cells = 0;
  PetscCallMPI(MPIU_Allreduce(&mine, &cells, 1, MPIU_INT, MPI_SUM, comm));
  if (why.empty() && cells == 0) why = "no triangles";
  if (why.empty()) {
    size_t last = meshes_.size(); // the last triangle mesh, if any
    for (size_t k = 0; k < meshes_.size(); ++k)
      if (meshes_[k].cells > 0) last = k;
    int same = last < meshes_.size() && meshes_[last].cells == cells && tri == triangles_, all;
    PetscCallMPI(MPIU_Allreduce(&same, &all, 1, MPI_INT, MPI_LAND, comm));
    if (all) {
      grid_mesh_.push_back(last);
      PetscFunctionReturn(0);
    }
    *dataset =
        surface_varies_ ? "fields/triangles_" + std::to_string(times_.size()) : "static/triangles";
    meshes_.push_back({*dataset, cells});
    grid_mesh_.push_back(meshes_.size() - 1);
    triangles_ = tri;
    *write = std::move(tri);
    PetscFunctionReturn(0);
  }
  if (!told_)
    PetscCall(PetscPrintf(comm,
                          "  note: -out_file: no triangulation of the particles (%s); the XDMF "
                          "index shows them as points\n",
                          why.c_str()));
  told_ = true;
  size_t points = meshes_.size();
  for (size_t k = 0; k < meshes_.size(); ++k)
    if (meshes_[k].cells == 0) points = k;
  if (points == meshes_.size()) meshes_.push_back({"static/connectivity", 0});
  grid_mesh_.push_back(points);
  if (!points_written_) { // 0 ... N-1, each rank its own particles
    PetscInt lo, hi;
    PetscCall(VecGetOwnershipRange(fields_[0].v, &lo, &hi));
    for (PetscInt i = lo / fields_[0].bs; i < hi / fields_[0].bs; ++i)
      write->push_back(i);
    *dataset = "static/connectivity";
    points_written_ = true;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode OutputSeries::Write(MPI_Comm comm, double t, Vec u) {
  PetscViewer v;
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCall(prepare_(u));
  std::vector<PetscInt> topo;
  std::string dataset;
  PetscCall(NextMesh(comm, &topo, &dataset));
  PetscCall(PetscViewerHDF5Open(comm, op_.file.c_str(),
                                created_ ? FILE_MODE_APPEND : FILE_MODE_WRITE, &v));
  if (!dataset.empty()) { // (M, 3) triangles or (N, 1) points, int32
    const size_t slash = dataset.rfind('/');
    IS is;
    PetscCall(ISCreateGeneral(comm, (PetscInt)topo.size(), topo.data(), PETSC_COPY_VALUES, &is));
    PetscCall(ISSetBlockSize(is, meshes_[grid_mesh_.back()].cells > 0 ? 3 : 1));
    PetscCall(PetscObjectSetName((PetscObject)is, dataset.substr(slash + 1).c_str()));
    PetscCall(PetscViewerHDF5PushGroup(v, ("/" + dataset.substr(0, slash)).c_str()));
    PetscCall(ISView(is, v));
    PetscCall(PetscViewerHDF5PopGroup(v));
    PetscCall(ISDestroy(&is));
  }
  if (!created_) {
    PetscCall(prov_.Write(v));
    PetscCall(PetscViewerHDF5PushGroup(v, "/static"));
    for (const Field &f : fields_)
      if (!f.varies) PetscCall(VecView(f.v, v));
    PetscCall(PetscViewerHDF5PopGroup(v));
  } else if (resumed_) { // a restart continues the series: say so beside the first run's provenance
    PetscInt restarts = 0;
    PetscCall(PetscViewerHDF5ReadAttribute(v, "/", "restarts", PETSC_INT, &restarts, &restarts));
    ++restarts;
    PetscCall(PetscViewerHDF5WriteAttribute(v, "/", "restarts", PETSC_INT, &restarts));
    const std::string prefix = "restart" + std::to_string(restarts) + "_";
    PetscCall(PetscViewerHDF5WriteAttribute(v, "/", (prefix + "time").c_str(), PETSC_REAL, &t));
    PetscCall(prov_.Write(v, prefix));
    resumed_ = false;
  }
  PetscCall(PetscViewerHDF5PushTimestepping(v));
  PetscCall(PetscViewerHDF5SetTimestep(v, (PetscInt)times_.size()));
  PetscCall(PetscViewerHDF5PushGroup(v, "/fields"));
  for (const Field &f : fields_)
    if (f.varies) PetscCall(VecView(f.v, v));
  PetscCall(PetscViewerHDF5PopGroup(v));
  if (!rank) PetscCall(VecSetValue(time_, 0, t, INSERT_VALUES));
  PetscCall(VecAssemblyBegin(time_));
  PetscCall(VecAssemblyEnd(time_));
  PetscCall(PetscViewerHDF5PushGroup(v, "/"));
  PetscCall(VecView(time_, v));
  PetscCall(PetscViewerHDF5PopGroup(v));
  PetscCall(PetscViewerHDF5PopTimestepping(v));
  PetscCall(PetscViewerDestroy(&v));
  times_.push_back(t);
  created_ = true;
  PetscCall(WriteXdmf(comm));
  PetscFunctionReturn(0);
}

// One grid per output time; the evolving fields are hyperslabs (one timestep) of their datasets.
PetscErrorCode OutputSeries::WriteXdmf(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  PetscCall(CheckOnRoot(comm, PETSC_ERR_FILE_WRITE, [&]() -> std::string {
    const std::string h5 =
        op_.file.substr(op_.file.rfind('/') == std::string::npos ? 0 : op_.file.rfind('/') + 1);
    const std::string n = std::to_string(n_), nt = std::to_string(times_.size());
    std::ostringstream x;
    x.precision(17);
    auto item = [&](const Field &f, size_t k) {
      const std::string comp = f.bs > 1 ? " " + std::to_string(f.bs) : "";
      const std::string dset = h5 + ":/" + (f.varies ? "fields/" : "static/") + f.name;
      if (!f.varies)
        return "<DataItem Dimensions=\"" + n + comp +
               "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + dset + "</DataItem>";
      const std::string rank = f.bs > 1 ? "3" : "2";
      // The comment is the key under which ParaView's XDMF reader caches a grid's geometry (the
      // text that opens its DataItem): without one it logs an error for each moving grid, and one
      // the same for every output would show the positions of the first output at every time.
      const std::string key =
          f.name == "position" ? "<!-- output " + std::to_string(k) + " -->" : "";
      std::string slab = "<DataItem ItemType=\"HyperSlab\" Dimensions=\"1 " + n + comp + "\">" +
                         key + "\n          <DataItem Dimensions=\"3 " + rank +
                         "\" Format=\"XML\">" + std::to_string(k) + " 0" + (f.bs > 1 ? " 0" : "") +
                         "  1 1" + (f.bs > 1 ? " 1" : "") + "  1 " + n + comp +
                         "</DataItem>\n          <DataItem Dimensions=\"" + nt + " " + n + comp +
                         "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + dset +
                         "</DataItem>\n        </DataItem>";
      return slab;
    };
    x << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf "
         "Version=\"3.0\">\n  <Domain>\n"
      << "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (size_t k = 0; k < times_.size(); ++k) {
      const Mesh &m = meshes_[grid_mesh_[k]];
      const std::string cells = std::to_string(m.cells);
      x << "    <Grid Name=\"t" << k << "\" GridType=\"Uniform\">\n      <Time Value=\""
        << times_[k] << "\"/>\n";
      if (m.cells > 0)
        x << "      <Topology TopologyType=\"Triangle\" NumberOfElements=\"" << cells
          << "\">\n        <DataItem Dimensions=\"" << cells << " 3\"";
      else
        x << "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
          << "\" NodesPerElement=\"1\">\n"
          << "        <DataItem Dimensions=\"" << n << " 1\"";
      x << " NumberType=\"Int\" Precision=\"" << sizeof(PetscInt) << "\" Format=\"HDF\">" << h5
        << ":/" << m.dataset << "</DataItem>\n      </Topology>\n";
      for (const Field &f : fields_) {
        if (f.name == "position")
          x << "      <Geometry GeometryType=\"XYZ\">\n        " << item(f, k)
            << "\n      </Geometry>\n";
        else
          x << "      <Attribute Name=\"" << f.name << "\" AttributeType=\""
            << (f.bs > 1 ? "Vector" : "Scalar") << "\" Center=\"Node\">\n        " << item(f, k)
            << "\n      </Attribute>\n";
      }
      x << "    </Grid>\n";
    }
    x << "    </Grid>\n  </Domain>\n</Xdmf>\n";
    const std::string path = XdmfPath(op_.file), tmp = path + ".tmp";
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << x.str();
    out.close();
    if (!out || std::rename(tmp.c_str(), path.c_str()) != 0)
      return "Option -out_file: cannot write the XDMF index " + path + ": " + std::strerror(errno);
    return "";
  }));
  PetscFunctionReturn(0);
}

} // namespace spamguv
