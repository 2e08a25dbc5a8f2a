#pragma once
// What the viewer page reads from a `seamesh run` output folder, and the
// self-contained static copy of the viewer (`seamesh view --static`).
//
// Layout seen by the page (both when served and when static):
//   index.html, viewer.js, viewer.css   the embedded web/dist assets
//   data.js                             window.SEAMESH_DATA: null when served; in a
//                                       static folder the manifest and base64 copies
//                                       of the files the page loads (file:// blocks fetch)
//   data/manifest.json                  {"files": [...]} the files of the output folder
//   data/<file>                         the output folder's files
#include <optional>
#include <string>
#include <vector>

namespace seamesh {

// MIME type for a file name by its extension ("application/octet-stream" when unknown).
std::string mime_type_for(const std::string& path);

// Decodes a request target ("/data/a%20b.png?x=1") into a relative path
// ("data/a b.png"; "" for "/"). Returns nullopt when the target is not an
// absolute path, has bad percent-encoding, or could leave the served root:
// a ".." or "." component, a backslash, a NUL or other control byte.
std::optional<std::string> sanitize_request_path(const std::string& target);

// The files of output folder `dir` the viewer may read, relative and sorted:
// regular files at its top level and in previews/ (no hidden files, no
// symlinks leaving the folder). Throws IoError when `dir` is not a folder.
std::vector<std::string> list_output_files(const std::string& dir);

// {"files": [...]} for data/manifest.json.
std::string manifest_json(const std::vector<std::string>& files);

// data.js of a static folder: the manifest and base64 copies of the files the
// page loads (scene*.glb, the trajectories' *.tum, summary.json with its loop edges) that exist in `dir`.
std::string static_data_js(const std::string& dir, const std::vector<std::string>& files);

// Writes a self-contained viewer into `out_dir` (created): the assets,
// data.js, data/manifest.json and copies of the files of `data_dir`. It opens
// from file:// or any static server. Throws IoError naming the path on
// failure, or when out_dir is data_dir itself.
void write_static_viewer(const std::string& data_dir, const std::string& out_dir);

}  // namespace seamesh
