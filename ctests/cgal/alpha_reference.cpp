// Reference weighted alpha shape computed with CGAL, used by tests/alpha_shape_cgal.rs.
//
// Usage: alpha_reference INPUT
//   INPUT: first line "ALPHA MODE" (MODE is "general" or "regularized"), then one disk per
//   line "x y r" (metres).  Weights are w = r*r computed in double, exactly as magpile does.
// Output (stdout), each block sorted ascending:
//   "dim D"       dimension of the regular triangulation (-1, 0, 1 or 2)
//   "h I"         input index I is not a vertex of the regular triangulation (hidden or a
//                 discarded duplicate)
//   "v I"         input index I is an alpha-shape vertex (CGAL's alpha_shape_vertices range)
//   "e I J"       an alpha-shape edge (CGAL's alpha_shape_edges range), I < J
//
// Points are inserted one by one in input order, so among exact duplicates with equal
// weights the first one in the input is the vertex that stays.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_2.h>
#include <CGAL/Alpha_shape_2.h>
#include <CGAL/Alpha_shape_vertex_base_2.h>
#include <CGAL/Alpha_shape_face_base_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/version.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

typedef CGAL::Exact_predicates_inexact_constructions_kernel K;
typedef K::FT FT;
typedef K::Point_2 Point;
typedef K::Weighted_point_2 Wpoint;

struct Index {
  long value = -1;
};

typedef CGAL::Regular_triangulation_vertex_base_2<K> Rvb;
typedef CGAL::Triangulation_vertex_base_with_info_2<Index, K, Rvb> Ivb;
typedef CGAL::Alpha_shape_vertex_base_2<K, Ivb> Avb;
typedef CGAL::Regular_triangulation_face_base_2<K> Rf;
typedef CGAL::Alpha_shape_face_base_2<K, Rf> Af;
typedef CGAL::Triangulation_data_structure_2<Avb, Af> Tds;
typedef CGAL::Regular_triangulation_2<K, Tds> Rt;
typedef CGAL::Alpha_shape_2<Rt> Alpha_shape;

int main(int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "--version") {
    std::printf("%s\n", CGAL_VERSION_STR);
    return 0;
  }
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s INPUT | --version\n", argv[0]);
    return 2;
  }
  std::ifstream in(argv[1]);
  double alpha;
  std::string mode;
  if (!(in >> alpha >> mode) || (mode != "general" && mode != "regularized")) {
    std::fprintf(stderr, "bad header\n");
    return 2;
  }
  std::vector<Wpoint> pts;
  double x, y, r;
  while (in >> x >> y >> r) pts.push_back(Wpoint(Point(x, y), r * r));

  Rt rt;
  std::vector<Rt::Vertex_handle> handle(pts.size());
  std::vector<bool> discarded(pts.size(), false);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    Rt::Vertex_handle v = rt.insert(pts[i]);
    if (v->info().value >= 0) {
      discarded[i] = true;  // equal duplicate: CGAL returned the existing vertex
    } else {
      v->info().value = static_cast<long>(i);
    }
    handle[i] = v;
  }
  std::vector<bool> hidden(pts.size(), false);
  for (std::size_t i = 0; i < pts.size(); ++i)
    hidden[i] = discarded[i] || handle[i]->is_hidden();

  int dim = rt.dimension();
  Alpha_shape as(rt, FT(alpha),
                 mode == "general" ? Alpha_shape::GENERAL : Alpha_shape::REGULARIZED);

  std::vector<long> verts;
  for (auto it = as.alpha_shape_vertices_begin(); it != as.alpha_shape_vertices_end(); ++it)
    verts.push_back((*it)->info().value);
  std::sort(verts.begin(), verts.end());

  std::vector<std::pair<long, long>> edges;
  for (auto it = as.alpha_shape_edges_begin(); it != as.alpha_shape_edges_end(); ++it) {
    Alpha_shape::Face_handle f = it->first;
    int i = it->second;
    long a = f->vertex(Alpha_shape::ccw(i))->info().value;
    long b = f->vertex(Alpha_shape::cw(i))->info().value;
    edges.push_back(std::make_pair(std::min(a, b), std::max(a, b)));
  }
  std::sort(edges.begin(), edges.end());

  std::printf("dim %d\n", dim);
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (hidden[i]) std::printf("h %zu\n", i);
  for (long v : verts) std::printf("v %ld\n", v);
  for (auto& e : edges) std::printf("e %ld %ld\n", e.first, e.second);
  return 0;
}
