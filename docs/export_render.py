"""Renders the first snapshot of a `grainscope export --vtk DIR` folder with VTK (Debian
python3-vtk9): the disks as grey circles, the contact network coloured by Fn, the walls; a
PNG, as ParaView would show it. Offscreen needs an X server: under xvfb-run on a machine
without a display (Debian xvfb).

    grainscope export runs/biaxial_small.h5 --vtk vtk/ --from 113.46 --to 113.47
    xvfb-run -a python3 docs/export_render.py out.png vtk/ [WIDTH HEIGHT]
"""
import vtk, glob, sys
d=vtk.vtkXMLPolyDataReader(); d.SetFileName(glob.glob(sys.argv[2] + '/disks_*.vtp')[0]); d.Update()
c=vtk.vtkXMLPolyDataReader(); c.SetFileName(glob.glob(sys.argv[2] + '/contacts_*.vtp')[0]); c.Update()
w=vtk.vtkXMLPolyDataReader(); w.SetFileName(glob.glob(sys.argv[2] + '/walls_*.vtp')[0]); w.Update()
# disks as circles: glyph a disk source scaled by radius
src=vtk.vtkRegularPolygonSource(); src.SetNumberOfSides(24); src.SetRadius(1.0)
pd=d.GetOutput(); pd.GetPointData().SetActiveScalars('radius')
g=vtk.vtkGlyph3D(); g.SetInputData(pd); g.SetSourceConnection(src.GetOutputPort()); g.SetScaleModeToScaleByScalar(); g.SetScaleFactor(1.0); g.SetColorModeToColorByScale()
gm=vtk.vtkPolyDataMapper(); gm.SetInputConnection(g.GetOutputPort()); gm.ScalarVisibilityOff()
ga=vtk.vtkActor(); ga.SetMapper(gm); ga.GetProperty().SetColor(0.85,0.85,0.85)
net=c.GetOutput(); net.GetCellData().SetActiveScalars('fn')
rng=net.GetCellData().GetArray('fn').GetRange()
lut=vtk.vtkLookupTable(); lut.SetHueRange(0.66,0.0); lut.SetTableRange(0, rng[1]); lut.Build()
cm=vtk.vtkPolyDataMapper(); cm.SetInputData(net); cm.SetScalarModeToUseCellData(); cm.SetLookupTable(lut); cm.SetScalarRange(0, rng[1])
ca=vtk.vtkActor(); ca.SetMapper(cm); ca.GetProperty().SetLineWidth(2.5); ca.SetPosition(0,0,0.001)
wm=vtk.vtkPolyDataMapper(); wm.SetInputData(w.GetOutput()); wa=vtk.vtkActor(); wa.SetMapper(wm); wa.GetProperty().SetColor(0,0,0); wa.GetProperty().SetLineWidth(3)
bar=vtk.vtkScalarBarActor(); bar.SetLookupTable(lut); bar.SetTitle('Fn'); bar.SetNumberOfLabels(5); bar.SetMaximumWidthInPixels(90); bar.SetUnconstrainedFontSize(True); bar.GetTitleTextProperty().SetFontSize(20); bar.GetLabelTextProperty().SetFontSize(14)
bar.GetTitleTextProperty().SetColor(0,0,0); bar.GetLabelTextProperty().SetColor(0,0,0)
r=vtk.vtkRenderer(); r.SetBackground(1,1,1); [r.AddActor(a) for a in (ga,ca,wa)]; r.AddActor2D(bar)
rw=vtk.vtkRenderWindow(); rw.SetOffScreenRendering(1); rw.AddRenderer(r); rw.SetSize(int(sys.argv[3]) if len(sys.argv) > 3 else 900, int(sys.argv[4]) if len(sys.argv) > 4 else 800)
r.ResetCamera(); rw.Render()
f=vtk.vtkWindowToImageFilter(); f.SetInput(rw); f.Update()
p=vtk.vtkPNGWriter(); p.SetFileName(sys.argv[1]); p.SetInputConnection(f.GetOutputPort()); p.Write()
print('wrote', sys.argv[1], 'fn range', rng)
