// The registry of views: one line per view, in the order of help texts and error messages
// (viewNames). GS_VIEW(Id) makes the enum value View::Id, described by `kViewId` in its own
// file views/<name>.cpp (ViewDescriptor, views.h). Included with GS_VIEW defined by views.h and
// views.cpp, so no include guard.
GS_VIEW(Ke)
GS_VIEW(KeNonaffine)
GS_VIEW(KeHot)
GS_VIEW(Velocity)
GS_VIEW(Sliding)
GS_VIEW(Boxes)
GS_VIEW(Forces)
GS_VIEW(Status)
GS_VIEW(Rotation)
GS_VIEW(Displacement)
