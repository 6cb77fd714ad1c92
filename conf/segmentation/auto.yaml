# Segmentation from pixels, never looking at the annotation: RGB (region growing over colour, convex merging)
# for images without depth, RGB-D (below) for scenes with a depth image.
mode: auto
match_iou: 0.5
params:
  saturation: 0.3    # saturation/value/colour steps fitted on GRE3D3's renders (saturated objects on grey)
  value: 0.12
  color_step: 18.0
  min_region: 100
  hue_degrees: 30.0
  cover: 0.97       # in the gap between GRE3D3's accepted (>= 0.982) and refused (<= 0.955) merges: fitted on GRE3D3's 20 images;
                    # GRE3D3 recoloured (python -m lsp_torch.synthetic.same_colour) refuses ball-cube unions at 0.965-0.970
  gap: 3
  min_area: 150
  max_aspect: 10.0
  # The picture's background (its edge's large smooth regions) and grey objects: chosen looking at the
  # perception figures of GRE3D3 and Stars2 flat (both reach 1.000 with them; the held-out corpora are the test)
  background_step: 6.0   # Lab; 14 and more leaks a white page into the light side of Stars2's cones
  background_area: 0.02
  edge_band: 0.02
  edge_share: 0.01
  # Region growing follows a gradual shading from a white table into a white ball: background pixels whose
  # colour (raw and Gaussian-smoothed, sigma background_blur) strays more than background_tolerance Lab from a
  # quadratic fit of their region's colour over the picture are not background. Fitted on the synthetic corpus
  # data=synthetic_rgb_stars2 (generator seed 0, 80 scenes; tolerance 2, 3, 4, 5, 6, 8, 12: object recall 0.746,
  # 0.781, 0.853, 0.859, 0.805, 0.754, 0.729; 0.582 off); GRE3D3, Stars2 flat, their copies and the other synthetic
  # RGB cases give the same figures from 4 up. Generator seed 1 is the test
  background_tolerance: 5.0
  background_blur: 1.0
  # ... and only where they touch a part of the picture that is not background, of background_seed px or more
  # (a white ball's lit side lies against its shaded side; a pool of light on the floor, which no quadratic
  # follows, lies apart). Set on hand-made pictures (tests/test_perception.py), not on any corpus: 20 px leaves
  # every corpus's figures as they were, 100 px lost the small white balls of synthetic_rgb_stars2 (0.874 -> 0.752)
  background_seed: 20
  grey_chroma: 8.0
  grey_opening: 5        # px; removes GRE3D3's wall lines and slivers (7 also works, 3 leaves lines)
  # Grey objects one behind another (no outline between them): flat faces (a cube's) grow apart from shaded
  # regions (a ball's, a cone's) and merge only with flat faces; thin flat regions that fade into shading are
  # shading bands, not faces. Values fitted on Stars2 flat's statistics (the rim share of its 360 cube faces is
  # 0.00, of its 324 shading bands 0.46-0.92; bands lie at most 2.9 px deep, faces at least 3.7); the width
  # rule was added after looking at the occluded copy (python -m lsp_torch.synthetic.occluded, a synthetic
  # corpus), where faces partly hidden by a ball of their grey fade into it. The held-out Stars2 pictures are the test
  flat_step: 1.0         # Lab; a pixel within this of its four neighbours is flat (PNG faces: std 0.0-0.4)
  face_smooth: 0.25      # a thin flat region whose foreground rim fades into shading more than this is a band
  band_width: 3.3        # px; a flat region reaching this far inside is a face whatever its rim
  # Shaded grey objects behind shaded ones (a ball behind a cone): Canny edges inside the grey foreground bar
  # region growing, and shaded regions whose lightness steps at their seam do not merge (a cone split at its
  # highlight steps ~0 there). Chosen looking at the occluded copy (synthetic): seam_step 3-25 give the same
  # segments. Only on noise-free pictures (Stars2's PNGs step 0.0 between background pixels, GRE3D3's JPEGs
  # 0.5-0.6, the synthetic renders 2.2): with noise, fixed Canny thresholds find texture inside objects
  # (synthetic_rgb_grey precision 0.81 -> 0.68 when forced on)
  canny_low: 50
  canny_high: 150        # 0: no edges
  edge_inset: 5          # px; edges this close to the foreground's border are silhouettes, not seams
  edge_noise: 1.0        # Lab; mean step between neighbouring background pixels below which edges are used
  seam_step: 8.0         # Lab; median lightness step across the seam above which shaded regions stay apart
  # Where a seam meets the outline (a T-junction: a cone in front of a ball) the 2 px rim inside edge_inset has
  # no edges, and its anti-aliased pixels linked the two regions. Rim pixels of the grey foreground at concave
  # turns of its silhouette bar growing: those whose disc of junction_radius is more than junction_share grey
  # foreground (a straight silhouette gives 0.54 / 0.62 at 0 / 1 px inside). Chosen on the occluded copy
  # (synthetic) with Stars2 flat held at 1.000: shares {0.65, 0.7, 0.72, 0.75} x radius {5, 7, 9} with a first
  # version that took the silhouette of all foreground, then 0.6-0.75 at radius 7 with this one; object recall /
  # precision there 0.913 / 0.958 -> 0.940 / 0.980 (0.929 / 0.978 at 0.7, 0.912 / 0.956 at 0.75; 0.6 bars
  # straight rims: Stars2 flat precision 0.71)
  junction_radius: 7     # px
  junction_share: 0.65   # 1.0: off
  # Two regions meeting along a straight seam (its pixels' sd off their line <= contact_bend px) at least
  # contact times the smaller region's side long merge from contact_cover up: two faces of a box whose top is
  # table-white, a bottle's shaded neck and body. Fitted on the six synthetic RGB cases (make perception-hard,
  # generator seed 0: contact {1.5, 2, 3, 4, 5} x contact_cover {0.8, 0.9} x contact_bend {1, 1.25, 1.5, 2, 3, off});
  # a looser bend merges same-coloured stacks (synthetic_rgb_stacks recall 0.855 -> 0.827). GRE3D3, Stars2 flat and
  # their copies give the same figures. Generator seed 1 is the test
  contact: 3.0
  contact_cover: 0.8
  contact_bend: 1.5     # px
# RGB-D scenes (a depth/ image and a camera): region growing over depth neighbours (section VI-A)
depth:
  plane_tolerance: 0.008
  ransac_iterations: 200
  depth_step: 0.012
  color_step: 10.0
  hue_degrees: 14.0
  box_gap: 0.035     # depth settings fitted on the synthetic renders
  min_region: 40
  min_area: 150
  max_aspect: 10.0
  max_depth: 3.0
  ransac_points: 4000   # points sampled for the table plane search
  floor_snap: 0.02      # m; a box starting lower reaches down to the table
  touch_px: 5           # px; square grown by when testing that parts touch
  behind_overlap: 0.7   # share of the narrower part's width shared by parts one behind the other
  # Same-coloured objects on or beside one another: a part with a horizontal face (normals up, a peak of its
  # height histogram) below its top splits at the face's height; what rises above stands on the face (a stack)
  # or beside it (its points outside the face's footprint follow it down). Fitted on the synthetic RGB-D
  # renders with same-coloured stacks (data.generator.scene.same_colour_stacks=1.0 stack_share=1.0, seed 0)
  face_bin: 0.004       # m; height band of a face
  # face_min_px and face_peak refitted in session 17 on generator seed 0 alone (grid face_peak {1.5, 2, 2.5,
  # 3, 4} x face_min_px {40, 60, 80, 100}; 100 / 4.0 before): a small support's top, mostly hidden by what
  # stands on it, holds 70-135 px, 2-4x a band. Seed 1's misses were read while diagnosing; seed 2 is the test
  face_min_px: 60       # px; a face smaller than this supports nothing
  face_peak: 2.0        # a face holds this many times the pixels of the part's median height band
  face_degrees: 25.0    # a face's normals lie within this of the table's up axis
  stack_inside: 0.5     # share of what rises above the face that stands over its footprint, for a stack
  stack_min_width: 0.035  # m; narrower upper parts stay with what they stand on (a bottle's neck on its body)
