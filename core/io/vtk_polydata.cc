#include "core/io/vtk_polydata.h"

#include <vtkCallbackCommand.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkErrorCode.h>
#include <vtkFieldData.h>
#include <vtkFloatArray.h>
#include <vtkIdList.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLDataParser.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <set>
#include <sstream>

#include "core/util/error.h"
#include "core/util/file_util.h"

namespace hair4d {
namespace fs = std::filesystem;

namespace {

// Collects the error and warning messages a VTK object emits, instead of
// letting them go to VTK's global output window (stderr).
class VtkMessages {
 public:
  explicit VtkMessages(vtkObject* object) {
    callback_->SetClientData(this);
    callback_->SetCallback(&VtkMessages::OnEvent);
    object->AddObserver(vtkCommand::ErrorEvent, callback_);
    object->AddObserver(vtkCommand::WarningEvent, callback_);
  }

  bool has_errors() const { return errors_ > 0; }
  // The first message, trimmed to its reason, for the user.
  std::string text() const { return messages_.empty() ? std::string() : messages_.front(); }

 private:
  static void OnEvent(vtkObject*, unsigned long event, void* client_data, void* call_data) {
    auto* self = static_cast<VtkMessages*>(client_data);
    if (event == vtkCommand::ErrorEvent) ++self->errors_;
    std::string message = call_data != nullptr ? static_cast<const char*>(call_data) : "";
    // VTK prefixes "ERROR: In <source file>, line N\n<class> (<address>): ".
    const size_t paren = message.find("): ");
    if (paren != std::string::npos) message = message.substr(paren + 3);
    while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) {
      message.pop_back();
    }
    self->messages_.push_back(message);
  }

  vtkNew<vtkCallbackCommand> callback_;
  int errors_ = 0;
  std::vector<std::string> messages_;
};

// Shortest of %.15g..%.17g that reads back to exactly `x` (0.01 stays "0.01").
std::string FormatDouble(double x) {
  char buffer[40];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof(buffer), "%.*g", precision, x);
    if (std::strtod(buffer, nullptr) == x) break;
  }
  return buffer;
}

std::string EscapeXml(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// Checks names, sizes (n tuples) and int32 values of `arrays`; FormatError naming `subject`.
void CheckArrays(const std::vector<PointArray>& arrays, size_t n, const std::string& kind,
                 const std::string& subject) {
  std::set<std::string> names;
  for (const PointArray& array : arrays) {
    if (array.name.empty()) throw FormatError(subject, kind + " array with an empty name");
    if (!names.insert(array.name).second) {
      throw FormatError(subject, "duplicate " + kind + " array '" + array.name + "'");
    }
    if (array.components < 1) {
      throw FormatError(subject, kind + " array '" + array.name + "' has " +
                                     std::to_string(array.components) + " components");
    }
    if (array.values.size() != n * static_cast<size_t>(array.components)) {
      throw FormatError(subject, kind + " array '" + array.name + "' has " +
                                     std::to_string(array.values.size()) + " values, expected " +
                                     std::to_string(n) + " " + kind + "s x " +
                                     std::to_string(array.components) + " components");
    }
    if (array.type == PointArray::Type::kInt32) {
      for (double v : array.values) {
        if (v != std::floor(v) || v < std::numeric_limits<int>::min() ||
            v > std::numeric_limits<int>::max()) {
          throw FormatError(subject, kind + " array '" + array.name +
                                         "' is int32 but holds value " + FormatDouble(v));
        }
      }
    }
  }
}

// Checks that `data` can be written; throws FormatError naming `subject`.
void ValidateForWrite(const PolyData& data, const std::string& subject) {
  const size_t n = data.points.size();
  if (n > static_cast<size_t>(std::numeric_limits<int>::max())) {
    throw FormatError(subject, "too many points");
  }
  for (size_t i = 0; i < n; ++i) {
    if (!data.points[i].allFinite()) {
      throw FormatError(subject, "point " + std::to_string(i) + " is not finite");
    }
  }
  auto check_index = [&](int index, const std::string& cell) {
    if (index < 0 || static_cast<size_t>(index) >= n) {
      throw FormatError(
          subject, cell + " refers to point " + std::to_string(index) + " of " + std::to_string(n));
    }
  };
  for (size_t i = 0; i < data.triangles.size(); ++i) {
    for (int index : data.triangles[i]) check_index(index, "triangle " + std::to_string(i));
  }
  for (size_t i = 0; i < data.lines.size(); ++i) {
    if (data.lines[i].size() < 2) {
      throw FormatError(subject, "line " + std::to_string(i) + " has fewer than 2 points");
    }
    for (int index : data.lines[i]) check_index(index, "line " + std::to_string(i));
  }
  CheckArrays(data.point_arrays, n, "point", subject);
  CheckArrays(data.cell_arrays, data.NumCells(), "cell", subject);
  std::set<std::string> names;
  for (const auto& [name, value] : data.field_values) {
    (void)value;
    if (name.empty()) throw FormatError(subject, "field value with an empty name");
    if (!names.insert(name).second) {
      throw FormatError(subject, "duplicate field value '" + name + "'");
    }
  }
}

vtkSmartPointer<vtkDataArray> ToVtkArray(const PointArray& array, size_t tuples) {
  vtkSmartPointer<vtkDataArray> out;
  if (array.type == PointArray::Type::kInt32) {
    out = vtkSmartPointer<vtkIntArray>::New();
  } else {
    out = vtkSmartPointer<vtkFloatArray>::New();
  }
  out->SetName(array.name.c_str());
  out->SetNumberOfComponents(array.components);
  out->SetNumberOfTuples(static_cast<vtkIdType>(tuples));
  for (size_t i = 0; i < array.values.size(); ++i) {
    out->SetComponent(static_cast<vtkIdType>(i / array.components),
                      static_cast<int>(i % array.components), array.values[i]);
  }
  return out;
}

vtkSmartPointer<vtkPolyData> ToVtk(const PolyData& data) {
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  vtkNew<vtkPoints> points;
  points->SetDataTypeToFloat();
  points->SetNumberOfPoints(static_cast<vtkIdType>(data.points.size()));
  for (size_t i = 0; i < data.points.size(); ++i) {
    points->SetPoint(static_cast<vtkIdType>(i), data.points[i].data());
  }
  poly->SetPoints(points);
  if (data.vertices && !data.points.empty()) {
    vtkNew<vtkCellArray> verts;
    for (size_t i = 0; i < data.points.size(); ++i) {
      const vtkIdType id = static_cast<vtkIdType>(i);
      verts->InsertNextCell(1, &id);
    }
    poly->SetVerts(verts);
  }
  if (!data.triangles.empty()) {
    vtkNew<vtkCellArray> polys;
    for (const auto& tri : data.triangles) {
      const vtkIdType ids[3] = {tri[0], tri[1], tri[2]};
      polys->InsertNextCell(3, ids);
    }
    poly->SetPolys(polys);
  }
  if (!data.lines.empty()) {
    vtkNew<vtkCellArray> lines;
    for (const auto& line : data.lines) {
      std::vector<vtkIdType> ids(line.begin(), line.end());
      lines->InsertNextCell(static_cast<vtkIdType>(ids.size()), ids.data());
    }
    poly->SetLines(lines);
  }
  for (const PointArray& array : data.point_arrays) {
    poly->GetPointData()->AddArray(ToVtkArray(array, data.points.size()));
  }
  for (const PointArray& array : data.cell_arrays) {
    poly->GetCellData()->AddArray(ToVtkArray(array, data.NumCells()));
  }
  if (!data.field_values.empty()) {
    vtkNew<vtkFieldData> field;
    for (const auto& [name, value] : data.field_values) {
      vtkNew<vtkDoubleArray> a;
      a->SetName(name.c_str());
      a->SetNumberOfComponents(1);
      a->InsertNextValue(value);
      field->AddArray(a);
    }
    poly->SetFieldData(field);
  }
  return poly;
}

// Cells of `cells` as point-index lists; FormatError if an index is out of range.
std::vector<std::vector<int>> ReadCells(vtkCellArray* cells, vtkIdType num_points,
                                        const std::string& kind, const std::string& subject) {
  std::vector<std::vector<int>> out;
  if (cells == nullptr) return out;
  vtkNew<vtkIdList> ids;
  for (vtkIdType c = 0; c < cells->GetNumberOfCells(); ++c) {
    cells->GetCellAtId(c, ids);
    std::vector<int> cell;
    for (vtkIdType k = 0; k < ids->GetNumberOfIds(); ++k) {
      const vtkIdType id = ids->GetId(k);
      if (id < 0 || id >= num_points) {
        throw FormatError(subject, kind + " " + std::to_string(c) + " refers to point " +
                                       std::to_string(id) + " of " + std::to_string(num_points));
      }
      cell.push_back(static_cast<int>(id));
    }
    out.push_back(std::move(cell));
  }
  return out;
}

// The numeric arrays of `arrays` (n tuples each); FormatError naming `subject`.
std::vector<PointArray> FromVtkArrays(vtkDataSetAttributes* arrays, vtkIdType n,
                                      const std::string& kind, const std::string& subject) {
  std::vector<PointArray> out_arrays;
  for (int a = 0; a < arrays->GetNumberOfArrays(); ++a) {
    vtkDataArray* array = arrays->GetArray(a);
    if (array == nullptr) continue;  // string or other non-numeric arrays
    const char* name = array->GetName();
    if (name == nullptr) throw FormatError(subject, kind + " array without a name");
    if (array->GetNumberOfTuples() != n) {
      throw FormatError(subject, kind + " array '" + name + "' has " +
                                     std::to_string(array->GetNumberOfTuples()) + " tuples for " +
                                     std::to_string(n) + " " + kind + "s");
    }
    PointArray out;
    out.name = name;
    out.components = array->GetNumberOfComponents();
    out.type = array->GetDataType() == VTK_FLOAT || array->GetDataType() == VTK_DOUBLE
                   ? PointArray::Type::kFloat32
                   : PointArray::Type::kInt32;
    out.values.reserve(static_cast<size_t>(n) * out.components);
    for (vtkIdType i = 0; i < n; ++i) {
      for (int c = 0; c < out.components; ++c) out.values.push_back(array->GetComponent(i, c));
    }
    out_arrays.push_back(std::move(out));
  }
  return out_arrays;
}

PolyData FromVtk(vtkPolyData* poly, const std::string& subject) {
  PolyData data;
  const vtkIdType n = poly->GetNumberOfPoints();
  data.points.reserve(static_cast<size_t>(n));
  for (vtkIdType i = 0; i < n; ++i) {
    double p[3];
    poly->GetPoint(i, p);
    data.points.emplace_back(p[0], p[1], p[2]);
  }
  if (poly->GetNumberOfStrips() > 0) {
    throw FormatError(subject, "triangle strips are not supported");
  }
  // Vertex cells carry no information beyond the points, which are all kept.
  data.vertices = poly->GetNumberOfVerts() > 0;
  for (auto& cell : ReadCells(poly->GetPolys(), n, "polygon", subject)) {
    if (cell.size() != 3) {
      throw FormatError(subject, "polygon with " + std::to_string(cell.size()) +
                                     " points; only triangles are supported");
    }
    data.triangles.push_back({cell[0], cell[1], cell[2]});
  }
  data.lines = ReadCells(poly->GetLines(), n, "line", subject);

  data.point_arrays = FromVtkArrays(poly->GetPointData(), n, "point", subject);
  data.cell_arrays = FromVtkArrays(poly->GetCellData(), poly->GetNumberOfCells(), "cell", subject);

  vtkFieldData* field = poly->GetFieldData();
  if (field != nullptr) {
    for (int a = 0; a < field->GetNumberOfArrays(); ++a) {
      vtkDataArray* array = field->GetArray(a);
      if (array == nullptr || array->GetName() == nullptr) continue;
      if (array->GetNumberOfTuples() != 1 || array->GetNumberOfComponents() != 1) {
        throw FormatError(subject, std::string("field data '") + array->GetName() +
                                       "' must hold exactly one value");
      }
      data.field_values.emplace_back(array->GetName(), array->GetComponent(0, 0));
    }
  }
  return data;
}

}  // namespace

const PointArray* PolyData::FindCellArray(const std::string& name) const {
  for (const PointArray& array : cell_arrays) {
    if (array.name == name) return &array;
  }
  return nullptr;
}

size_t PolyData::NumCells() const {
  return (vertices ? points.size() : 0) + lines.size() + triangles.size();
}

const PointArray* PolyData::FindArray(const std::string& name) const {
  for (const PointArray& array : point_arrays) {
    if (array.name == name) return &array;
  }
  return nullptr;
}

void WritePolyData(const fs::path& path, const PolyData& data) {
  ValidateForWrite(data, path.string());
  vtkSmartPointer<vtkPolyData> poly = ToVtk(data);
  // VTK encodes into memory; WriteFileAtomically then publishes the bytes and
  // reports short writes and fsync failures (a full disk) that VTK's own file
  // stream can miss when it is closed.
  vtkNew<vtkXMLPolyDataWriter> writer;
  VtkMessages messages(writer);
  writer->SetInputData(poly);
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();
  writer->SetCompressorTypeToZLib();
  writer->SetCompressionLevel(1);
  writer->SetHeaderTypeToUInt64();
  writer->WriteToOutputStringOn();
  const int ok = writer->Write();
  if (ok != 1 || writer->GetErrorCode() != vtkErrorCode::NoError || messages.has_errors()) {
    std::string reason = "VTK cannot encode the polydata";
    if (writer->GetErrorCode() != vtkErrorCode::NoError) {
      reason +=
          std::string(" (") + vtkErrorCode::GetStringFromErrorCode(writer->GetErrorCode()) + ")";
    }
    if (!messages.text().empty()) reason += ": " + messages.text();
    throw IoError(path.string(), reason);
  }
  WriteFileAtomically(path, writer->GetOutputString());
}

PolyData ReadPolyData(const fs::path& path) {
  const std::string subject = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(subject, "file does not exist");
  if (!fs::is_regular_file(path, ec)) throw IoError(subject, "not a regular file");
  // Reading the bytes first gives an IoError for unreadable files.
  ReadFile(path);

  vtkNew<vtkXMLPolyDataReader> reader;
  VtkMessages messages(reader);
  if (reader->CanReadFile(path.c_str()) == 0) {
    throw FormatError(subject, "not a VTK XML PolyData (.vtp) file");
  }
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkPolyData* poly = reader->GetOutput();
  if (reader->GetErrorCode() != vtkErrorCode::NoError || messages.has_errors() || poly == nullptr) {
    std::string reason = "cannot read VTK PolyData (corrupt or truncated)";
    if (!messages.text().empty()) reason += ": " + messages.text();
    throw FormatError(subject, reason);
  }
  return FromVtk(poly, subject);
}

void WritePvd(const fs::path& path, const std::vector<PvdEntry>& entries) {
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\"?>\n"
      << "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      << "  <Collection>\n";
  for (const PvdEntry& entry : entries) {
    if (!std::isfinite(entry.time_s)) {
      throw FormatError(path.string(), "time of '" + entry.file + "' is not finite");
    }
    if (entry.file.empty()) throw FormatError(path.string(), "entry with an empty file name");
    xml << "    <DataSet timestep=\"" << FormatDouble(entry.time_s)
        << "\" group=\"\" part=\"0\" file=\"" << EscapeXml(entry.file) << "\"/>\n";
  }
  xml << "  </Collection>\n</VTKFile>\n";
  WriteFileAtomically(path, xml.str());
}

std::vector<PvdEntry> ReadPvd(const fs::path& path) {
  const std::string subject = path.string();
  const std::string text = ReadFile(path);
  vtkNew<vtkXMLDataParser> parser;
  VtkMessages messages(parser);
  std::istringstream stream(text);
  parser->SetStream(&stream);
  if (parser->Parse() == 0 || messages.has_errors() || parser->GetRootElement() == nullptr) {
    std::string reason = "malformed XML";
    if (!messages.text().empty()) reason += ": " + messages.text();
    throw FormatError(subject, reason);
  }
  vtkXMLDataElement* root = parser->GetRootElement();
  const char* type = root->GetAttribute("type");
  if (std::string(root->GetName()) != "VTKFile" || type == nullptr ||
      std::string(type) != "Collection") {
    throw FormatError(subject, "not a ParaView collection (<VTKFile type=\"Collection\">)");
  }
  vtkXMLDataElement* collection = root->FindNestedElementWithName("Collection");
  if (collection == nullptr) throw FormatError(subject, "no <Collection> element");
  std::vector<PvdEntry> entries;
  for (int i = 0; i < collection->GetNumberOfNestedElements(); ++i) {
    vtkXMLDataElement* element = collection->GetNestedElement(i);
    if (std::string(element->GetName()) != "DataSet") continue;
    const std::string where = "<DataSet> #" + std::to_string(i);
    const char* file = element->GetAttribute("file");
    if (file == nullptr || *file == '\0') {
      throw FormatError(subject, where + " has no 'file' attribute");
    }
    const char* timestep = element->GetAttribute("timestep");
    if (timestep == nullptr) throw FormatError(subject, where + " has no 'timestep' attribute");
    char* end = nullptr;
    const double time_s = std::strtod(timestep, &end);
    if (end == timestep || *end != '\0' || !std::isfinite(time_s)) {
      throw FormatError(subject, where + ": 'timestep' is not a finite number (got '" +
                                     std::string(timestep) + "')");
    }
    entries.push_back({time_s, file});
  }
  return entries;
}

}  // namespace hair4d
