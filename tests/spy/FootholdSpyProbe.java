// Starts the real lcm-spy (lcm.spy.Spy) in this JVM, waits until its channel table shows
// CHANNEL decoded as TYPE (lcm-spy shows the class name it resolved the type by fingerprint from the classpath,
// i.e. from foothold_lcmtypes.jar), saves a screenshot of its window, and exits 0.
// Exits 1 when the channel never appears decoded within the timeout.
import java.awt.Component;
import java.awt.Container;
import java.awt.Frame;
import java.awt.Rectangle;
import java.awt.Robot;
import java.awt.image.BufferedImage;
import java.io.File;
import javax.imageio.ImageIO;
import javax.swing.JTable;
import javax.swing.SwingUtilities;

public class FootholdSpyProbe {
    private static JTable findTable(Component component) {
        if (component instanceof JTable) return (JTable) component;
        if (component instanceof Container) {
            for (Component child : ((Container) component).getComponents()) {
                JTable table = findTable(child);
                if (table != null) return table;
            }
        }
        return null;
    }

    /** The type column of CHANNEL's row in lcm-spy's table, or null. */
    private static String typeShownFor(String channel) throws Exception {
        final String[] result = {null};
        SwingUtilities.invokeAndWait(() -> {
            for (Frame frame : Frame.getFrames()) {
                JTable table = findTable(frame);
                if (table == null) continue;
                for (int row = 0; row < table.getRowCount(); ++row) {
                    if (channel.equals(String.valueOf(table.getValueAt(row, 0)))) {
                        result[0] = String.valueOf(table.getValueAt(row, 1));
                    }
                }
            }
        });
        return result[0];
    }

    private static void screenshot(String path) throws Exception {
        for (Frame frame : Frame.getFrames()) {
            if (!frame.isShowing()) continue;
            Rectangle bounds = frame.getBounds();
            BufferedImage image = new Robot().createScreenCapture(bounds);
            ImageIO.write(image, "png", new File(path));
            return;
        }
    }

    public static void main(String[] args) throws Exception {
        if (args.length < 3) {
            System.err.println("usage: FootholdSpyProbe CHANNEL TYPE SCREENSHOT.png [TIMEOUT_S]");
            System.exit(2);
        }
        String channel = args[0];
        String expectedType = args[1];
        double timeoutS = args.length > 3 ? Double.parseDouble(args[3]) : 20.0;
        new lcm.spy.Spy(System.getenv("LCM_DEFAULT_URL"));
        long deadline = System.currentTimeMillis() + (long) (timeoutS * 1000);
        String shown = null;
        while (System.currentTimeMillis() < deadline) {
            shown = typeShownFor(channel);
            if (expectedType.equals(shown)) {
                Thread.sleep(500);  // let the table repaint its rate columns
                screenshot(args[2]);
                System.out.println("lcm-spy decoded " + channel + " as " + shown);
                System.exit(0);
            }
            Thread.sleep(200);
        }
        System.err.println("lcm-spy did not decode " + channel + " as " + expectedType
                           + " (shown: " + shown + ")");
        System.exit(1);
    }
}
